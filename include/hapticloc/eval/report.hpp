#pragma once
// Reports: docs/results.md (`hapticloc results`) rendered from an ExperimentResult and the
// configuration that produced it, the tactile SVD aggregated over seeds, and the summary.json of
// `hapticloc evaluate`.
// Pure functions of their inputs (the date and machine are passed in), so they are tested directly.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hapticloc/eval/experiment.hpp"

namespace hapticloc {

/// The tactile SVD (Section III-D) of one feature over the seeds it ran with.
struct SvdAggregate {
  std::string feature;
  std::string form;                    ///< "uncentred", "centred" or "standardized" (the paper's form)
  std::uint64_t first_seed = 0;        ///< the seed of `first_values`
  Eigen::VectorXd first_values;        ///< singular values of the first run of the feature
  std::vector<Stat> normalized;        ///< sigma_i / sigma_1 over seeds, i = 0.. (longest spectrum)
  Stat rank_tol, rank_energy;          ///< SvdSpectrum::rank_tol / rank_energy over seeds
};

/// Per feature in order of first appearance: the uncentred, the centred, then the standardized spectrum
/// (the paper's form, TactileSvd::standardized). Runs without
/// an SVD (empty spectra) contribute nothing; a feature with no SVD at all is left out.
std::vector<SvdAggregate> aggregate_svd(const std::vector<ExperimentRun>& runs);

/// `hapticloc evaluate`'s summary.json (docs/evaluation.md): the evaluation's feature, seed and test
/// swipes, and per model its summary_figures (NaN as null) with its step counters.
nlohmann::json evaluation_summary_json(const Evaluation& ev);

/// Which curve of an evaluation: by position along the feature (curve.csv), by step within the swipe
/// (step_curve.csv), by hand travel since the swipe's start (distance_curve.csv).
enum class CurveKind { kPosition, kStep, kDistance };

/// `hapticloc evaluate`'s curve files (docs/evaluation.md): header
/// "model,<position|step|distance>,mean_error,mean_variance,prior_error,steps,swipes", one row per model and bin.
std::string evaluation_curve_csv(const Evaluation& ev, CurveKind kind = CurveKind::kPosition);

/// Table cells of the reports (results.md and its fitted section): v in printf format `f`, "–" if v
/// is not finite; a Stat as "mean ± sd", "–" without samples, and with one sample its value alone if
/// `bare_single` (the sd of one run says nothing).
std::string format_value(const char* f, double v);
std::string format_stat(const Stat& s, const char* f = "%.3f", bool bare_single = false);

/// What the report says about where and how it was made (not measured by the experiment itself).
struct ReportContext {
  std::string command;  ///< the command line that produced the result, e.g. "hapticloc results --seeds 1,2,3"
  std::string date;     ///< e.g. "2026-12-14 04:00 UTC"
  std::string machine;  ///< e.g. "Linux 6.1 x86_64, 2 hardware threads"
};

/// The current UTC time as "YYYY-MM-DD HH:MM UTC", and this machine as "<os> <release> <arch>, <n>
/// hardware threads", for a ReportContext.
std::string utc_now();
std::string machine_description();

// docs/results.md is written by three commands: `results` the body, `task-results` and `fit-results`
// a section each between their own markers, which every writer keeps.
/// `document` with the part from `begin` to `end` (markers included) replaced by `section`, which
/// carries its own markers; appended if the document has none.
std::string splice_section(const std::string& document, const std::string& section, const std::string& begin,
                           const std::string& end);
/// The part of `document` from `begin` to `end`, markers included; empty if it has none.
std::string extract_section(const std::string& document, const std::string& begin, const std::string& end);

/// docs/results.md: the findings table (paper_findings), the summary figures, the curves, the SVD
/// table (if config.svd) and the runs. The preamble states the configuration actually used: training
/// scans and test swipes from config.sim, particles, Q, injection and k from config.evaluation.
std::string render_results_markdown(const ExperimentResult& result, const ExperimentConfig& config,
                                    const ReportContext& context);

}  // namespace hapticloc
