// hapticloc evaluate: error and variance curves over a test scan, per model (Figs. 6d, 7, 9, 11, 12).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "commands.hpp"
#include "hapticloc/core/error.hpp"
#include "hapticloc/eval/evaluation.hpp"
#include "hapticloc/eval/report.hpp"
#include "hapticloc/io/atomic_file.hpp"
#include "hapticloc/io/corpus.hpp"
#include "hapticloc/io/paths.hpp"
#include "hapticloc/map/map_file.hpp"
#include "options.hpp"

namespace hapticloc::cli {

namespace {

// Before any file is read: --models must name at least one model.
void cfg_check_models(const std::string& models) {
  if (split_list(models).empty()) throw ConfigError("--models names no model");
}

// Without a feature: the step curve and the step figures.
void print_step_table(const Evaluation& ev, std::ostream& os) {
  char buf[256];
  os << "no feature: " << ev.test_swipes
     << " test swipes; mean L2 error (in) / mean particle variance (in^2) by step within the swipe\n  step";
  for (const auto& m : ev.models) {
    std::snprintf(buf, sizeof buf, " | %24s", m.model.c_str());
    os << buf;
  }
  os << "\n";
  std::size_t steps = 0;
  for (const auto& m : ev.models) steps = std::max(steps, m.step_curve.size());
  for (std::size_t i = 0; i < steps; ++i) {
    std::snprintf(buf, sizeof buf, "  %4zu", i + 1);
    os << buf;
    for (const auto& m : ev.models) {
      if (i < m.step_curve.size())
        std::snprintf(buf, sizeof buf, " | %12.4f %11.6f", m.step_curve[i].mean_error, m.step_curve[i].mean_variance);
      else
        std::snprintf(buf, sizeof buf, " | %24s", "-");
      os << buf;
    }
    os << "\n";
  }
  for (const auto& m : ev.models) {
    const auto& t = m.step_summary;
    std::snprintf(buf, sizeof buf,
                  "  %-26s final %.4f | after %zu steps %.4f | converged below %g: %.0f%% of swipes, after %.1f steps | "
                  "mean %.4f\n",
                  m.model.c_str(), t.swipe_final_mean_error, ev.after_steps, t.error_after_steps, ev.converge_threshold,
                  100 * t.converged_fraction, t.mean_steps_to_converge, t.step_mean_error);
    os << buf;
  }
}

void print_table(const Evaluation& ev, std::ostream& os) {
  if (!ev.has_feature) return print_step_table(ev, os);
  char buf[256];
  os << "feature " << (ev.feature.empty() ? "(unnamed)" : ev.feature) << ": " << ev.test_swipes
     << " test swipes; mean L2 error (in) / mean particle variance (in^2) by position along the swipe from the feature centre\n";
  os << "  pos(in)";
  for (const auto& m : ev.models) {
    std::snprintf(buf, sizeof buf, " | %24s", m.model.c_str());
    os << buf;
  }
  os << "\n";
  // Rows: every bin that has data in some model (curve.csv has the same bins, with counts).
  std::vector<double> positions;
  for (const auto& m : ev.models)
    for (const auto& c : m.curve) positions.push_back(c.position);
  std::sort(positions.begin(), positions.end());
  positions.erase(std::unique(positions.begin(), positions.end(), [](double a, double b) { return std::abs(a - b) < 1e-9; }),
                  positions.end());
  for (const double pos : positions) {
    std::snprintf(buf, sizeof buf, "  %+7.2f", pos);
    os << buf;
    for (const auto& m : ev.models) {
      const CurveBin* bin = nullptr;
      for (const auto& c : m.curve)
        if (std::abs(c.position - pos) < 1e-9) bin = &c;
      if (bin)
        std::snprintf(buf, sizeof buf, " | %12.3f %11.4f", bin->mean_error, bin->mean_variance);
      else
        std::snprintf(buf, sizeof buf, " | %24s", "-");
      os << buf;
    }
    os << "\n";
  }
  for (const auto& m : ev.models) {
    const auto& s = m.summary;
    std::snprintf(buf, sizeof buf,
                  "  %-26s min %.3f at %+.2f | window %.3f | pre-contact %.3f | post-contact %.3f | final %.3f | prior %.3f\n",
                  m.model.c_str(), s.min_mean_error, s.min_at, s.window_mean_error, s.pre_contact_mean_error,
                  s.post_contact_mean_error, s.final_mean_error, s.prior_mean_error);
    os << buf;
  }
}

}  // namespace

void add_evaluate(CLI::App& app) {
  struct Args {
    std::string map, log, out, models = "proprio";
    double bin_width = 0.05, converge_threshold = 0.05;
    std::size_t threads = 0, after_steps = 10;
    bool quiet = false;
    FilterOptions filter;
  };
  auto args = std::make_shared<Args>();
  auto* sub = app.add_subcommand("evaluate", "Error and variance curves over a test scan with ground truth");
  sub->add_option("--map", args->map, "Map file from 'hapticloc train'")->required();
  sub->add_option("--log", args->log, "Test scan CSV with ground-truth x, y")->required();
  sub->add_option("--out", args->out, "Directory for curve.csv and summary.json")->required();
  std::string names;
  for (const auto& n : model_names()) names += (names.empty() ? "" : ", ") + n;
  sub->add_option("--models", args->models, "Comma-separated models: " + names)->capture_default_str();
  add_length(sub, "--bin-width", args->bin_width, 0.0, 1e6, true, "Bin width of the position and distance curves");
  add_count(sub, "--after-steps", args->after_steps, 1, 1000000, "N of the 'error after the first N steps' figure");
  add_length(sub, "--converge-threshold", args->converge_threshold, 0.0, 1e6, true,
             "A swipe has converged once its error stays below this");
  add_count(sub, "--threads", args->threads, 0, 1024, "Worker threads (0: all cores); results do not depend on it");
  sub->add_flag("--quiet", args->quiet, "Do not print the table");
  add_filter_options(sub, args->filter);
  sub->callback([args] {
    cfg_check_models(args->models);
    check_output_directory(args->out);
    require_input_file(args->map);
    require_input_file(args->log);
    const std::string curve_path = (std::filesystem::path(args->out) / "curve.csv").string();
    const std::string step_path = (std::filesystem::path(args->out) / "step_curve.csv").string();
    const std::string distance_path = (std::filesystem::path(args->out) / "distance_curve.csv").string();
    const std::string summary_path = (std::filesystem::path(args->out) / "summary.json").string();
    refuse_outputs_over_inputs({{"--out", curve_path}, {"--out", step_path}, {"--out", distance_path}, {"--out", summary_path}},
                               {{"--map", args->map}, {"--log", args->log}, {"the log's sidecar", sidecar_path(args->log)}});
    const auto map = load_map(args->map);
    apply_map_defaults(args->filter, *map);
    EvaluationConfig cfg;
    cfg.models = split_list(args->models);
    for (const auto& name : cfg.models) {
      const std::string note = check_model_limits(name, *map, args->filter.model);
      if (!note.empty()) std::cerr << "hapticloc evaluate: note: " << note << "\n";
    }
    CorpusReadOptions ro;
    ro.require_state = true;
    ro.state_needed_by = "an evaluation log (the ground truth)";
    ro.expected = map->channels();
    ro.default_unit = map->meta().unit;
    ro.default_unit_origin = "the unit of the map's training corpus (the log has no sidecar)";
    const Corpus test = read_corpus(args->log, ro);
    print_warnings("evaluate", test.warnings);
    {
      // Ground truth far outside the map: most often a unit mismatch.
      const Box2 b = map->bounds(), t = bounding_box(test.state);
      const double far = std::max({b.width(), b.height(), 1e-9});
      if (t.x_max > b.x_max + far || t.x_min < b.x_min - far || t.y_max > b.y_max + far || t.y_min < b.y_min - far)
        std::cerr << "hapticloc evaluate: warning: " << args->log << ": the log's states (x in [" << t.x_min << ", "
                  << t.x_max << "], y in [" << t.y_min << ", " << t.y_max << "] in) are far outside the map's (x in ["
                  << b.x_min << ", " << b.x_max << "], y in [" << b.y_min << ", " << b.y_max << "] in): the log is read in "
                  << test.sidecar.unit << " (" << test.unit_origin << "), the map's corpus was in " << map->meta().unit
                  << "\n";
    }
    cfg.model = args->filter.model;
    cfg.localizer = args->filter.localizer;
    // Each model with the values the map stores for it (hapticloc fit), unless an option overrides them.
    for (const auto& name : cfg.models) {
      FilterOptions o = args->filter;
      if (!apply_map_defaults(o, *map, name).empty()) cfg.per_model[name] = {o.model, o.localizer};
    }
    cfg.bin_width = args->bin_width;
    cfg.after_steps = args->after_steps;
    cfg.converge_threshold = args->converge_threshold;
    cfg.threads = args->threads;
    Progress progress("evaluate " + (test.sidecar.feature.empty() ? args->log : test.sidecar.feature));
    progress.status("building " + std::to_string(cfg.models.size()) + " model(s)");
    cfg.progress = [&progress](std::size_t d, std::size_t t) { progress.update(d, t); };
    const Evaluation ev = evaluate(map, test, cfg);
    progress.finish();

    // Every file is complete before any is renamed into place: a full disk leaves none. Without a
    // feature there is no position curve: a curve.csv of an earlier run is removed, not left stale.
    make_output_directory(args->out);
    std::vector<std::unique_ptr<AtomicFile>> files;
    auto add = [&files](const std::string& path, const std::string& text) {
      files.push_back(std::make_unique<AtomicFile>(path));
      files.back()->stream() << text;
    };
    if (ev.has_feature) add(curve_path, evaluation_curve_csv(ev, CurveKind::kPosition));
    add(step_path, evaluation_curve_csv(ev, CurveKind::kStep));
    add(distance_path, evaluation_curve_csv(ev, CurveKind::kDistance));
    add(summary_path, evaluation_summary_json(ev).dump(2) + "\n");
    for (auto& f : files) f->close();
    for (auto& f : files) f->commit();
    if (!ev.has_feature) {
      std::error_code ec;
      std::filesystem::remove(curve_path, ec);
    }
    if (!args->quiet) print_table(ev, std::cout);
  });
}

}  // namespace hapticloc::cli
