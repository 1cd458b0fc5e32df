// hapticloc bench: filter updates per second over a log, per model and particle count, on the state
// lattice against the exact path measured in the same run, and against the log's own sample rate.
// --matrix: the same over the benchmark matrix of corpora (eval/bench_matrix.hpp), with the NumPy
// baseline, map-build timings and the memory-bandwidth bound; JSON for docs/performance.md.
#include <cstdio>
#include <iostream>
#include <limits>

#include "commands.hpp"
#include "hapticloc/core/error.hpp"
#include "hapticloc/core/limits.hpp"
#include "hapticloc/eval/bench_matrix.hpp"
#include "hapticloc/eval/filter_benchmark.hpp"
#include "hapticloc/eval/lattice_agreement.hpp"
#include "hapticloc/eval/python_baseline.hpp"
#include "hapticloc/io/atomic_file.hpp"
#include "hapticloc/io/paths.hpp"
#include "hapticloc/map/map_file.hpp"
#include "options.hpp"

#ifndef HAPTICLOC_BASELINE_SCRIPT
#define HAPTICLOC_BASELINE_SCRIPT "bench/baseline.py"
#endif

namespace hapticloc::cli {

namespace {

// Map-build timings (--build-pairs) beyond this are refused before any corpus is generated.
constexpr std::size_t kMaxBuildPairs = 100'000'000;


// Checked and atomic: a full disk is an error, not an empty or cut file.
void write_json(const std::string& path, const nlohmann::json& j) {
  if (path.empty()) return;
  AtomicFile f(path);
  f.stream() << j.dump(2) << "\n";
  f.commit();
}

std::string fmt_rate(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, v >= 100 ? "%.0f" : "%.1f", v);
  return buf;
}

void print_matrix(const nlohmann::json& j) {
  std::printf("matrix: %zu corpora, %zu measurements, %zu baseline measurements, %.0f s\n", j["corpora"].size(),
              j["rows"].size(), j["baseline_rows"].size(), j["seconds"].get<double>());
  std::printf("worst case over corpora (whole filter step, updates/s, %d CPU(s) allowed):\n",
              j["hardware"]["cpus_allowed"].get<int>());
  std::printf("  %-26s %10s %8s %12s  %s\n", "model", "particles", "path", "upd/s", "corpus");
  for (const auto& w : j["worst_case"])
    std::printf("  %-26s %10zu %8s %12s  %s\n", w["model"].get<std::string>().c_str(), w["particles"].get<std::size_t>(),
                w["path"].get<std::string>().c_str(), fmt_rate(w["updates_per_s"].get<double>()).c_str(),
                w["corpus"].get<std::string>().c_str());
  if (!j["worst_ratio"].empty()) {
    std::printf("worst ours / numpy baseline:\n");
    for (const auto& w : j["worst_ratio"])
      std::printf("  %-26s %10zu %8s %11.1fx  %s\n", w["model"].get<std::string>().c_str(),
                  w["particles"].get<std::size_t>(), w["path"].get<std::string>().c_str(), w["ratio"].get<double>(),
                  w["corpus"].get<std::string>().c_str());
  }
  if (!j["worst_lattice_agreement"].empty()) {
    std::printf("lattice against exact, largest 95th percentile of |difference| over corpora (nats):\n");
    for (const auto& a : j["worst_lattice_agreement"])
      std::printf("  %-26s %10.3g  %s\n", a["model"].get<std::string>().c_str(), a["p95"].get<double>(),
                  a["corpus"].get<std::string>().c_str());
  }
  for (const auto& m : j["map_builds"])
    std::printf("map build, %zu pairs: map %.3f s, with models %.3f s, peak RSS %.0f MiB\n", m["pairs"].get<std::size_t>(),
                m["map_seconds"].get<double>(), m["total_seconds"].get<double>(),
                static_cast<double>(m["peak_rss_bytes"].get<std::size_t>()) / 1048576.0);
  for (const auto& a : j["agreement"])
    if (!a.value("ok", false)) std::printf("baseline DISAGREES on %s: %s\n", a["corpus"].get<std::string>().c_str(), a.dump().c_str());
  for (const auto& e : j["baseline_errors"])
    std::printf("baseline failed on %s: %s\n", e["corpus"].get<std::string>().c_str(), e["error"].get<std::string>().c_str());
}

}  // namespace

void add_bench(CLI::App& app) {
  struct Args {
    std::string map, log, json;
    // --matrix
    bool matrix = false, quick = false, no_synthetic = false, no_python = false;
    std::string features = "bump,snap,grommet", seeds = "1-10", corpora, build_pairs = "25000,2500000";
    std::string python = "/usr/bin/python3", script = HAPTICLOC_BASELINE_SCRIPT, work_dir, baseline_corpora;
    double baseline_max_seconds = 2.0, tolerance = 1e-8;
    std::string models = "proprio,proprio+tactile,proprio+tactile-gmm,proprio+tactile-gmm-onoff";
    std::string counts = "75,1000,100000";
    std::size_t steps = 300, repeats = 1;
    double max_seconds = 5.0;
    bool no_baseline = false, no_agreement = false;
    FilterOptions filter;
  };
  auto args = std::make_shared<Args>();
  auto* sub = app.add_subcommand("bench", "Filter updates per second per model and particle count (lattice vs exact, same run)");
  sub->add_option("--map", args->map, "Map file from 'hapticloc train' (not with --matrix)");
  sub->add_option("--log", args->log, "Log whose rows are replayed (cycled) as measurements (not with --matrix)");
  sub->add_option("--models", args->models, "Comma-separated models (--matrix: all registered models)")->capture_default_str();
  sub->add_option("--particle-counts", args->counts, "Comma-separated particle counts (--matrix: 75,100000)")
      ->capture_default_str();
  sub->add_flag("--matrix", args->matrix, "Run the benchmark matrix of corpora (docs/performance.md)");
  sub->add_flag("--quick", args->quick, "--matrix: shrink every corpus and the map-build sizes (tests, smoke runs)");
  sub->add_option("--features", args->features, "--matrix: simulated features")->capture_default_str();
  sub->add_option("--seeds", args->seeds, "--matrix: simulator seeds, e.g. 1-10 or 1,4")->capture_default_str();
  sub->add_flag("--no-synthetic", args->no_synthetic, "--matrix: leave out the synthetic corpora");
  sub->add_option("--corpora", args->corpora, "--matrix: only these corpora (e.g. bump-s1,syn-6in)");
  sub->add_option("--build-pairs", args->build_pairs, "--matrix: map-build timings at these pair counts (0: none)")
      ->capture_default_str();
  sub->add_option("--python", args->python, "--matrix: Python with numpy + scipy for bench/baseline.py")->capture_default_str();
  sub->add_flag("--no-python", args->no_python, "--matrix: skip the NumPy/SciPy baseline");
  sub->add_option("--baseline-corpora", args->baseline_corpora, "--matrix: run the baseline on these corpora only");
  sub->add_option("--baseline-script", args->script, "--matrix: path of bench/baseline.py")->capture_default_str();
  add_real(sub, "--baseline-max-seconds", args->baseline_max_seconds, 0.0, 86400.0, true,
           "--matrix: time budget per baseline measurement");
  add_real(sub, "--tolerance", args->tolerance, 0.0, 1.0, true, "--matrix: baseline agreement, |a - b| <= tol * max(1, |a|)");
  sub->add_option("--work-dir", args->work_dir, "--matrix: keep the corpora's files here (default: a removed temp dir)");
  add_count(sub, "--steps", args->steps, 1, 1'000'000, "Filter updates per measurement");
  add_real(sub, "--max-seconds", args->max_seconds, 0.0, 86400.0, true, "Stop a measurement early (after >= 3 updates) past this");
  add_count(sub, "--repeats", args->repeats, 1, 1000,
            "Timed runs per measurement (the same steps and seed) while they fit in --max-seconds; the median is "
            "reported (--matrix: 5)");
  sub->add_flag("--no-baseline", args->no_baseline, "Skip the exact-path baseline");
  sub->add_flag("--no-agreement", args->no_agreement,
                "Skip measuring each model's lattice against its exact path (|difference| at states that could carry weight)");
  sub->add_option("--json", args->json, "Also write the table as JSON to this file");
  add_filter_options(sub, args->filter, false);  // --particle-counts replaces --particles
  sub->callback([args, sub] {
    if (args->matrix) {
      refuse_outputs_over_inputs({{"--json", args->json}}, {{"--baseline-script", args->script}});
      if (!args->map.empty() || !args->log.empty()) throw ConfigError("bench: --matrix builds its own corpora; drop --map/--log");
      BenchMatrixConfig mc;
      mc.features = split_list(args->features);
      mc.seeds = parse_seed_list("--seeds", args->seeds, 1);
      mc.synthetic = !args->no_synthetic;
      mc.only = split_list(args->corpora);
      mc.quick = args->quick;
      mc.bench.models = sub->count("--models") ? split_list(args->models) : model_names();
      mc.bench.particles = parse_counts("--particle-counts", sub->count("--particle-counts") ? args->counts : "75,100000", 1,
                                        limits::kMaxParticles);
      mc.bench.steps = sub->count("--steps") ? args->steps : 100;
      mc.bench.max_seconds = sub->count("--max-seconds") ? args->max_seconds : 2.0;
      mc.bench.repeats = sub->count("--repeats") ? args->repeats : 5;
      // --state-grid 0: the lattice rows are the exact path already.
      mc.bench.exact_baseline = !args->no_baseline && args->filter.model.state_grid != 0.0;
      mc.agreement = mc.bench.exact_baseline && !args->no_agreement;
      mc.bench.localizer = args->filter.localizer;
      mc.bench.model = args->filter.model;
      mc.build_pairs.clear();
      for (const std::size_t n : parse_counts("--build-pairs", sub->count("--build-pairs") || !args->quick ? args->build_pairs : "2000,20000",
                                              0, kMaxBuildPairs))
        if (n > 0) mc.build_pairs.push_back(n);  // 0: none
      mc.work_dir = args->work_dir;
      mc.baseline_max_seconds = args->baseline_max_seconds;
      mc.baseline_only = split_list(args->baseline_corpora);
      mc.baseline_tolerance = args->tolerance;
      if (!args->no_python) {
        if (!python_has_numpy_scipy(args->python))
          throw ConfigError("bench --matrix: '" + args->python + "' cannot import numpy and scipy (scripts/setup.sh installs "
                            "python3-numpy and python3-scipy), or pass --no-python");
        mc.python = args->python;
        mc.baseline_script = args->script;
      }
      Progress progress("bench --matrix");
      // The JSON is rewritten after every corpus, so an interrupted run still leaves its figures.
      const nlohmann::json j = bench_matrix(
          mc, [&](const MatrixProgress& p) { progress.update(p.done, p.total, p.what); },
          [&](const nlohmann::json& partial) { write_json(args->json, partial); });
      write_json(args->json, j);
      print_matrix(j);
      if (!j["baseline_agrees"].get<bool>() && !mc.python.empty())
        throw ConfigError("bench --matrix: the NumPy baseline disagreed with hapticloc or failed (see above)");
      return;
    }
    if (args->map.empty() || args->log.empty()) throw ConfigError("bench: --map and --log are required (or --matrix)");
    const auto counts = parse_counts("--particle-counts", args->counts, 1, limits::kMaxParticles);  // before any work
    require_input_file(args->map);
    require_input_file(args->log);
    refuse_outputs_over_inputs({{"--json", args->json}}, {{"--map", args->map}, {"--log", args->log}});
    const auto map = load_map(args->map);
    apply_map_defaults(args->filter, *map);
    CorpusReadOptions ro;
    ro.expected = map->channels();
    const Corpus log = read_corpus(args->log, ro);
    FilterBenchConfig cfg;
    cfg.models = split_list(args->models);
    cfg.particles = counts;
    cfg.steps = args->steps;
    cfg.max_seconds = args->max_seconds;
    cfg.repeats = args->repeats;
    cfg.exact_baseline = !args->no_baseline;
    // Each model with the values `hapticloc fit` stored for it (unless an option gives them), as localize runs it.
    std::vector<FilterOptions> per_model;
    for (const auto& name : cfg.models) {
      FilterOptions o = args->filter;
      apply_map_defaults(o, *map, name);
      const std::string note = check_model_limits(name, *map, o.model);
      if (!note.empty()) std::cerr << "hapticloc bench: note: " << note << "\n";
      per_model.push_back(std::move(o));
    }
    cfg.localizer = args->filter.localizer;
    cfg.model = args->filter.model;
    Progress progress("bench");
    FilterBenchResult r;
    for (std::size_t m = 0; m < cfg.models.size(); ++m) {
      FilterBenchConfig one = cfg;
      one.models = {cfg.models[m]};
      one.localizer = per_model[m].localizer;
      one.model = per_model[m].model;
      const FilterBenchResult part = bench_filter(map, log, one, [&](std::size_t done, std::size_t total) {
        progress.update(m * total + done, cfg.models.size() * total);
      });
      r.rows.insert(r.rows.end(), part.rows.begin(), part.rows.end());
      r.log_rows_per_s = part.log_rows_per_s;
    }
    const double rate = r.log_rows_per_s;
    std::printf("log %s: %zu rows, %.1f rows/s recorded; updates/s (wall) of the whole filter step%s\n",
                args->log.c_str(), log.size(), rate,
                args->repeats > 1 ? (", median of up to " + std::to_string(args->repeats) + " runs").c_str() : "");
    std::printf("%-26s %10s %14s %14s %9s %11s\n", "model", "particles", "lattice upd/s", "exact upd/s", "speedup",
                "x realtime");
    nlohmann::json j = {{"log_rows_per_s", rate}, {"rows", nlohmann::json::array()}};
    for (std::size_t i = 0; i < r.rows.size(); ++i) {
      const auto& a = r.rows[i];
      if (!a.lattice && cfg.model.state_grid != 0.0) continue;  // printed beside its lattice row
      const FilterBenchRow* b = (i + 1 < r.rows.size() && !r.rows[i + 1].lattice && cfg.model.state_grid != 0.0 &&
                                 r.rows[i + 1].model == a.model && r.rows[i + 1].particles == a.particles)
                                    ? &r.rows[i + 1]
                                    : nullptr;
      char exact[32] = "-", ratio[32] = "-", real[32] = "-";
      if (b) std::snprintf(exact, sizeof exact, "%.1f", b->updates_per_s);
      if (b && b->updates_per_s > 0) std::snprintf(ratio, sizeof ratio, "%.1fx", a.updates_per_s / b->updates_per_s);
      if (rate > 0) std::snprintf(real, sizeof real, "%.1fx", a.updates_per_s / rate);
      std::printf("%-26s %10zu %14.1f %14s %9s %11s\n", a.model.c_str(), a.particles, a.updates_per_s, exact, ratio, real);
    }
    for (const auto& a : r.rows)
      j["rows"].push_back({{"model", a.model},
                           {"particles", a.particles},
                           {"path", a.lattice ? "lattice" : "exact"},
                           {"threads", a.threads},
                           {"steps", a.steps},
                           {"seconds", a.seconds},
                           {"model_seconds", a.model_seconds},
                           {"updates_per_s", a.updates_per_s},
                           {"cold_step_seconds", a.cold_step_seconds},
                           {"runs", a.run_updates_per_s}});
    // The lattice's error on this map and log, beside its speed (with the exact path: the baseline).
    j["lattice_agreement"] = nlohmann::json::array();
    if (cfg.exact_baseline && !args->no_agreement) {
      const LatticeAgreementConfig ac;
      bool header = false;
      for (std::size_t m = 0; m < cfg.models.size(); ++m) {
        const auto a = lattice_agreement(cfg.models[m], map, per_model[m].model, log, ac);
        if (!a) continue;
        if (!header)
          std::printf("lattice against exact, |difference| at states within %.0f nats of their log row's best:\n",
                      ac.window_nats);
        header = true;
        std::printf("  %-26s median %.3g, 95th percentile %.3g, max %.3g nats (%zu of %zu states, %zu log rows)\n",
                    a->model.c_str(), a->median, a->p95, a->max, a->weighted, a->states, a->rows);
        j["lattice_agreement"].push_back(to_json(*a));
      }
    }
    write_json(args->json, j);
  });
}

}  // namespace hapticloc::cli
