// hapticloc bench: filter updates per second over a log, per model and particle count, on the state
// lattice against the exact path measured in the same run, and against the log's own sample rate.
#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "hapticloc/core/error.hpp"
#include "hapticloc/core/limits.hpp"
#include "hapticloc/eval/filter_benchmark.hpp"
#include "hapticloc/io/atomic_file.hpp"
#include "hapticloc/io/paths.hpp"
#include "hapticloc/map/map_file.hpp"
#include "options.hpp"

namespace hapticloc::cli {

void add_bench(CLI::App& app) {
  struct Args {
    std::string map, log, json;
    std::string models = "proprio,proprio+tactile,proprio+tactile-gmm,proprio+tactile-gmm-onoff";
    std::string counts = "75,1000,100000";
    std::size_t steps = 300;
    double max_seconds = 5.0;
    bool no_baseline = false;
    FilterOptions filter;
  };
  auto args = std::make_shared<Args>();
  auto* sub = app.add_subcommand("bench", "Filter updates per second per model and particle count (lattice vs exact, same run)");
  sub->add_option("--map", args->map, "Map file from 'hapticloc train'")->required();
  sub->add_option("--log", args->log, "Log whose rows are replayed (cycled) as measurements")->required();
  sub->add_option("--models", args->models, "Comma-separated models")->capture_default_str();
  sub->add_option("--particle-counts", args->counts, "Comma-separated particle counts")->capture_default_str();
  add_count(sub, "--steps", args->steps, 1, 1'000'000, "Filter updates per measurement");
  add_real(sub, "--max-seconds", args->max_seconds, 0.0, 86400.0, true, "Stop a measurement early (after >= 3 updates) past this");
  sub->add_flag("--no-baseline", args->no_baseline, "Skip the exact-path baseline");
  sub->add_option("--json", args->json, "Also write the table as JSON to this file");
  add_filter_options(sub, args->filter, false);  // --particle-counts replaces --particles
  sub->callback([args] {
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
    for (const auto& name : cfg.models) {
      const std::string note = check_model_limits(name, *map, args->filter.model);
      if (!note.empty()) std::cerr << "hapticloc bench: note: " << note << "\n";
    }
    cfg.steps = args->steps;
    cfg.max_seconds = args->max_seconds;
    cfg.exact_baseline = !args->no_baseline;
    cfg.localizer = args->filter.localizer;
    cfg.model = args->filter.model;
    Progress progress("bench");
    const FilterBenchResult r =
        bench_filter(map, log, cfg, [&](std::size_t done, std::size_t total) { progress.update(done, total); });
    const double rate = r.log_rows_per_s;
    std::printf("log %s: %zu rows, %.1f rows/s recorded; updates/s (wall) of the whole filter step\n", args->log.c_str(),
                log.size(), rate);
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
                           {"steps", a.steps},
                           {"seconds", a.seconds},
                           {"updates_per_s", a.updates_per_s}});
    if (!args->json.empty()) {
      AtomicFile f(args->json);  // checked: a full disk is an error, not an empty file
      f.stream() << j.dump(2) << "\n";
      f.commit();
    }
  });
}

}  // namespace hapticloc::cli
