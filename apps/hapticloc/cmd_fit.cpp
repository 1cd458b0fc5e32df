// hapticloc fit: corpus CSV -> haptic map with parameters chosen on held-out data (docs/models.md, "Fitting").
#include <chrono>
#include <iostream>

#include "commands.hpp"
#include "hapticloc/core/error.hpp"
#include "hapticloc/core/limits.hpp"
#include "hapticloc/eval/parameter_fit.hpp"
#include "hapticloc/io/atomic_file.hpp"
#include "hapticloc/io/corpus.hpp"
#include "hapticloc/io/paths.hpp"
#include "hapticloc/map/map_file.hpp"
#include "options.hpp"

namespace hapticloc::cli {

void add_fit(CLI::App& app) {
  struct Args {
    std::string corpus, out, curves, models = "tactile,tactile-gmm";
    std::size_t k = 30, folds = 4, rows = 400, swipes = 16, steps = 400, threads = 0, particles = 75;
    std::uint64_t seed = 1;
    bool no_filter = false;
  };
  auto args = std::make_shared<Args>();
  auto* sub = app.add_subcommand(
      "fit", "Build a haptic map with each model's parameters chosen on held-out training data (k, floor, Sigma_x, "
             "Sigma_t, Q, re-draw fraction)");
  sub->add_option("--corpus", args->corpus, "Training corpus CSV (with x, y states); its sidecar FILE.json is read if present")->required();
  sub->add_option("--out", args->out, "Map file to write, with the fitted parameters (format version 3)")->required();
  sub->add_option("--curves", args->curves, "Validation curves CSV to write (default: OUT.curves.csv)");
  std::string names;
  for (const auto& n : model_names()) names += (names.empty() ? "" : ", ") + n;
  sub->add_option("--models", args->models, "Comma-separated models to fit: " + names)->capture_default_str();
  add_count(sub, "--k", args->k, 1, limits::kMaxK, "The map's own k (the default of models without a fitted k)");
  add_count(sub, "--folds", args->folds, 2, 100, "Folds (by scan with >= 3 scans, else by swipe; never by row)");
  add_count(sub, "--rows-per-fold", args->rows, 1, 1000000, "Held-out rows scored per fold and candidate (an even stride)");
  add_count(sub, "--swipes-per-fold", args->swipes, 1, 100000, "Held-out swipes filtered per fold and candidate (Q, re-draw)");
  add_count(sub, "--steps-per-fold", args->steps, 1, 100000000,
            "Held-out filter steps per fold and candidate: whole swipes are added until this is reached");
  add_count(sub, "--particles", args->particles, 1, limits::kMaxParticles, "Particles of the held-out filter runs (paper: 75)");
  add_seed(sub, "--seed", args->seed, "Seed of the held-out filter runs");
  add_count(sub, "--threads", args->threads, 0, 1024, "Worker threads (0: all cores); results do not depend on it");
  sub->add_flag("--no-filter", args->no_filter, "Fit the measurement models only (keep the paper's Q and re-draw fraction)");
  sub->callback([args] {
    const auto t0 = std::chrono::steady_clock::now();
    const auto models = split_list(args->models);
    if (models.empty()) throw ConfigError("--models names no model");
    const std::string curves = args->curves.empty() ? args->out + ".curves.csv" : args->curves;
    require_input_file(args->corpus);
    refuse_outputs_over_inputs({{"--out", args->out}, {"--curves", curves}},
                               {{"--corpus", args->corpus}, {"the corpus's sidecar", sidecar_path(args->corpus)}});
    CorpusReadOptions ro;
    ro.require_state = true;
    Progress progress("fit");
    ro.progress = [&progress](std::uintmax_t done, std::uintmax_t total) {
      progress.update(static_cast<std::size_t>(done), static_cast<std::size_t>(total), "reading");
    };
    const Corpus corpus = read_corpus(args->corpus, ro);
    print_warnings("fit", corpus.warnings);
    FitConfig cfg;
    cfg.models = models;
    cfg.folds = args->folds;
    cfg.max_rows_per_fold = args->rows;
    cfg.max_swipes_per_fold = args->swipes;
    cfg.max_steps_per_fold = args->steps;
    cfg.fit_filter = !args->no_filter;
    cfg.threads = args->threads;
    cfg.filter.particles = args->particles;
    cfg.filter.seed = args->seed;
    cfg.progress = [&progress](const std::string& what, std::size_t d, std::size_t t) { progress.update(d, t, what); };
    progress.status("building the folds' maps");
    const FitResult fit = fit_parameters(corpus, cfg);
    progress.finish();
    MapConfig mc{args->k};
    mc.fitted = fit.fitted;
    const auto map = HapticMap::build(corpus, mc);
    AtomicFile csv(curves);
    csv.stream() << validation_curves_csv(fit);
    csv.close();
    save_map(*map, args->out);
    csv.commit();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cerr << "hapticloc fit: " << map->size() << " training pairs, " << fit.fitted.folds << ", "
              << fit.fitted.values.size() << " values fitted -> " << args->out << ", curves -> " << curves << " (" << s
              << " s); 'hapticloc info " << args->out << "' shows them\n";
  });
}

}  // namespace hapticloc::cli
