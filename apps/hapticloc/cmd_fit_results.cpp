// hapticloc fit-results: the paper's experiments with the defaults and with parameters fitted to each
// training corpus (run_fitted_experiment), plus optional real recordings, written as the "Findings with
// fitted parameters" section of docs/results.md (replaced in place between its markers, appended if
// absent).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "commands.hpp"
#include "hapticloc/core/error.hpp"
#include "hapticloc/eval/fitted_results.hpp"
#include "hapticloc/eval/report.hpp"
#include "hapticloc/io/atomic_file.hpp"
#include "hapticloc/io/corpus.hpp"
#include "hapticloc/io/paths.hpp"
#include "options.hpp"

namespace hapticloc::cli {

namespace {


}  // namespace

void add_fit_results(CLI::App& app) {
  struct Args {
    std::string seeds = "1,2,3", out = "docs/results.md", features = "bump,snap,grommet", models;
    std::string real_train, real_test, real_label = "real recording", real_models = "tactile,tactile-gmm";
    std::size_t threads = 0, rows = 400, swipes = 16, steps = 400;
  };
  auto args = std::make_shared<Args>();
  auto* sub = app.add_subcommand(
      "fit-results", "Rerun the paper's experiments with fitted parameters (and real recordings); write that section "
                     "of docs/results.md");
  sub->add_option("--seeds", args->seeds, "Run seeds, e.g. 1,2,3 or 1-10")->capture_default_str();
  sub->add_option("--out", args->out, "Markdown file whose fitted-parameters section is replaced (or appended)")
      ->capture_default_str();
  sub->add_option("--features", args->features, "Comma-separated simulated features (empty: none)")->capture_default_str();
  std::string models;
  for (const auto& n : paper_models()) models += (models.empty() ? "" : ",") + n;
  args->models = models;
  sub->add_option("--models", args->models, "Comma-separated models of the findings, each fitted")->capture_default_str();
  sub->add_option("--real-train", args->real_train, "A real recording's training corpus CSV (with x, y; its sidecar is read)");
  sub->add_option("--real-test", args->real_test, "The recording's test log CSV with ground truth (with --real-train)");
  sub->add_option("--real-label", args->real_label, "What the report calls the recording")->capture_default_str();
  sub->add_option("--real-models", args->real_models, "Comma-separated models run on the recording")->capture_default_str();
  add_count(sub, "--rows-per-fold", args->rows, 1, 1000000, "As hapticloc fit: held-out rows scored per fold and candidate");
  add_count(sub, "--swipes-per-fold", args->swipes, 1, 100000, "As hapticloc fit: held-out swipes filtered per fold and candidate");
  add_count(sub, "--steps-per-fold", args->steps, 1, 100000000, "As hapticloc fit: held-out filter steps per fold and candidate");
  add_count(sub, "--threads", args->threads, 0, 1024, "Worker threads of the fits and evaluations (0: all cores)");
  sub->callback([args] {
    FittedExperimentConfig cfg;
    cfg.experiment.seeds = parse_seed_list("--seeds", args->seeds);
    cfg.experiment.features = split_list(args->features);
    cfg.experiment.models = split_list(args->models);
    cfg.experiment.evaluation.threads = args->threads;
    cfg.fit.threads = args->threads;
    cfg.fit.max_rows_per_fold = args->rows;
    cfg.fit.max_swipes_per_fold = args->swipes;
    cfg.fit.max_steps_per_fold = args->steps;
    if (args->real_train.empty() != args->real_test.empty())
      throw ConfigError("--real-train and --real-test go together (a recording needs both)");
    if (!args->real_train.empty()) {
      require_input_file(args->real_train);
      require_input_file(args->real_test);
      refuse_outputs_over_inputs({{"--out", args->out}},
                                 {{"--real-train", args->real_train},
                                  {"--real-train's sidecar", sidecar_path(args->real_train)},
                                  {"--real-test", args->real_test},
                                  {"--real-test's sidecar", sidecar_path(args->real_test)}});
      RealRecording rec;
      rec.label = args->real_label;
      rec.models = split_list(args->real_models);
      if (rec.models.empty()) throw ConfigError("--real-models names no model");
      CorpusReadOptions ro;
      ro.require_state = true;
      rec.train = read_corpus(args->real_train, ro);
      print_warnings("fit-results", rec.train.warnings);
      ro.state_needed_by = "a test log (the ground truth)";
      ro.expected = rec.train.channels;
      ro.default_unit = rec.train.sidecar.unit;
      ro.default_unit_origin = "the unit of the training corpus (the log has no sidecar)";
      rec.test = read_corpus(args->real_test, ro);
      print_warnings("fit-results", rec.test.warnings);
      cfg.recordings.push_back(std::move(rec));
    }
    if (cfg.experiment.features.empty() && cfg.recordings.empty())
      throw ConfigError("--features names no feature and no recording is given (--real-train, --real-test)");
    const std::string doc = read_document(args->out);  // before the work: an unreadable file fails now
    Progress progress("fit-results");
    cfg.progress = [&progress](std::size_t d, std::size_t t, const std::string& what) { progress.update(d, t, what); };
    const FittedExperimentResult r = run_fitted_experiment(cfg);
    progress.finish();
    std::string command = "hapticloc fit-results --seeds " + args->seeds;
    if (args->features != "bump,snap,grommet")
      command += " --features " + (args->features.empty() ? std::string("''") : args->features);
    if (args->rows != 400) command += " --rows-per-fold " + std::to_string(args->rows);
    if (args->swipes != 16) command += " --swipes-per-fold " + std::to_string(args->swipes);
    if (args->steps != 400) command += " --steps-per-fold " + std::to_string(args->steps);
    if (!cfg.recordings.empty()) command += " --real-train TRAIN.csv --real-test TEST.csv";
    const auto parent = std::filesystem::path(args->out).parent_path();
    if (!parent.empty()) make_output_directory(parent.string());
    AtomicFile f(args->out);
    f.stream() << splice_section(doc, render_fitted_section(r, cfg, command, utc_now(), machine_description()),
                                 kFittedSectionBegin, kFittedSectionEnd);
    f.commit();
    std::printf("hapticloc fit-results: %zu runs, %zu recordings in %.1f s -> %s\n", r.fits.size(), r.recordings.size(),
                r.wall_s, args->out.c_str());
  });
}

}  // namespace hapticloc::cli
