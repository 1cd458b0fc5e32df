// hapticloc task: the insertion tasks of Section IV-B in closed loop on the simulator (run_trials):
// simulate the training day, train the map, then N trials of place -> swipe -> filter -> stop -> act.
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "hapticloc/core/error.hpp"
#include "hapticloc/eval/insertion_task.hpp"
#include "hapticloc/eval/task_report.hpp"
#include "hapticloc/io/atomic_file.hpp"
#include "hapticloc/models/model_registry.hpp"
#include "hapticloc/sim/swipe_simulator.hpp"
#include "options.hpp"

namespace hapticloc::cli {

void add_task(CLI::App& app) {
  struct Args {
    std::string task = "thumb-in-bump", out, model = "proprio+tactile-gmm-onoff", thresholds, compensate = "none";
    double drift = 0, power = TaskConfig{}.likelihood_power, min_ess = TaskConfig{}.min_ess_fraction,
           confidence = TaskConfig{}.act_confidence;
    std::size_t trials = 100, jobs = 0, particles = 0;
    std::uint64_t seed = 1;
    int max_swipes = 4;
    double threshold = 0;
  };
  auto args = std::make_shared<Args>();
  auto* sub = app.add_subcommand("task", "Run an insertion task of Section IV-B over simulated trials (docs/tasks.md)");
  sub->add_option("--task", args->task, "thumb-in-bump or grommet")->capture_default_str();
  add_count(sub, "--trials", args->trials, 1, 1000000, "Trials (each: a new unknown placement)");
  add_seed(sub, "--seed", args->seed, "Run seed: the training day's material and every trial's draws derive from it");
  sub->add_option("--out", args->out, "Directory for summary.json, trials.csv and sweep.csv (created)")->required();
  std::string names;
  for (const auto& n : model_names()) names += (names.empty() ? "" : ", ") + n;
  sub->add_option("--model", args->model, "Measurement model: " + names)->capture_default_str();
  add_real(sub, "--threshold", args->threshold, 0.0, 1e6, true,
           "Stopping threshold on the particle covariance trace, in^2 (default: from the tolerance and --act-confidence)");
  add_real(sub, "--act-confidence", args->confidence, 0.0, 1.0, true,
           "Default threshold: act once P(error < tolerance) reaches this under the filter's covariance "
           "(trace < tolerance^2 / ln(1 / (1 - c)); docs/tasks.md)")
      ->capture_default_str();
  sub->add_option("--thresholds", args->thresholds, "Comma-separated thresholds for the sweep (sweep.csv)");
  add_count(sub, "--jobs", args->jobs, 0, 1024, "Parallel trials (0: all cores); results do not depend on it");
  add_count(sub, "--particles", args->particles, 0, 1000000, "Particles per filter (0: the tasks' default, 3000)");
  add_count(sub, "--max-swipes", args->max_swipes, 1, 100, "Swipes before a trial gives up");
  add_real(sub, "--likelihood-power", args->power, 0.0, 1.0, true,
           "Temper the likelihood by this power (docs/tasks.md: correlated samples)");
  add_real(sub, "--min-ess", args->min_ess, 0.0, 1.0, false,
           "Stop only when the weights' effective sample size is at least this fraction of the particles")
      ->capture_default_str();
  add_real(sub, "--drift", args->drift, 0.0, 100.0, false,
           "Run the trials on a day B drifted by D (docs/simulator.md; 1 = a different day), map from day A");
  sub->add_option("--compensate", args->compensate, "Drift compensation: none, rezero or online (docs/tasks.md)")
      ->capture_default_str();
  sub->callback([args] {
    TaskConfig cfg;
    cfg.task = task_by_name(args->task);
    cfg.trials = args->trials;
    cfg.seed = args->seed;
    cfg.model = args->model;
    cfg.jobs = args->jobs;
    cfg.max_swipes = args->max_swipes;
    cfg.compensate = compensation_by_name(args->compensate);
    cfg.likelihood_power = args->power;
    cfg.min_ess_fraction = args->min_ess;
    cfg.act_confidence = args->confidence;
    if (args->particles > 0) cfg.filter.particles = args->particles;
    cfg.thresholds.push_back(args->threshold > 0 ? args->threshold : stopping_threshold(cfg.task.tolerance, cfg.act_confidence));
    for (const auto& t : split_list(args->thresholds)) cfg.thresholds.push_back(parse_real("--thresholds", t, 0.0, 1e6, true));
    check_output_directory(args->out);
    Progress progress("task " + cfg.task.name);
    progress.status("simulating the training day and building the map");
    sim::SimConfig sc;
    sc.feature = cfg.task.feature;
    const sim::SwipeSimulator day_a(sc, cfg.seed);
    const auto map = HapticMap::build(day_a.training_corpus());
    // Day B: the same material (same seed), with the drift drawn from the run seed.
    sim::SimConfig sb = sc;
    sb.drift.level = args->drift;
    sb.drift.seed = sim::drift_seed(cfg.seed);
    const sim::SwipeSimulator day_b(sb, cfg.seed);
    const sim::SwipeSimulator& world = args->drift > 0 ? day_b : day_a;
    cfg.model_config.k = map->config().k;
    cfg.progress = [&progress](std::size_t d, std::size_t t, std::size_t ok) {
      char b[64];
      std::snprintf(b, sizeof b, "success %.1f %%", 100.0 * static_cast<double>(ok) / static_cast<double>(d));
      progress.update(d, t, b);
    };
    const TaskResult r = run_trials(map, world, cfg);
    progress.finish();
    make_output_directory(args->out);
    const auto dir = std::filesystem::path(args->out);
    AtomicFile summary((dir / "summary.json").string()), trials((dir / "trials.csv").string()),
        sweep((dir / "sweep.csv").string());
    nlohmann::json extra = {{"drift", args->drift}, {"compensate", args->compensate}};
    if (args->drift > 0) extra["drift_realized"] = world.drift().to_json();
    summary.stream() << task_result_json(r, extra).dump(2) << "\n";
    trials.stream() << task_trials_csv(r);
    sweep.stream() << task_sweep_csv(r);
    summary.close();
    trials.close();
    sweep.close();
    summary.commit();
    trials.commit();
    sweep.commit();
    const TaskSummary& s = r.summaries[0];
    std::printf("hapticloc task %s: %zu/%zu succeeded (%.1f %%, 95 %% CI %.1f-%.1f %%); %zu confident-wrong, %zu out of "
                "swipes; median %.2f s to act, error %.3f in; coverage95 %.1f %% -> %s\n",
                cfg.task.name.c_str(), s.successes, s.trials, 100 * s.success_rate, 100 * s.ci95_lo, 100 * s.ci95_hi,
                s.confident_wrong, s.out_of_swipes, s.seconds_median, s.error_median, 100 * s.coverage95,
                args->out.c_str());
  });
}

}  // namespace hapticloc::cli
