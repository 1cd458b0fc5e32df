#include "hapticloc/eval/bench_matrix.hpp"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <random>

#include "hapticloc/core/error.hpp"
#include "hapticloc/core/vector_math.hpp"
#include "hapticloc/eval/lattice_agreement.hpp"
#include "hapticloc/eval/python_baseline.hpp"
#include "hapticloc/eval/resource_probe.hpp"
#include "hapticloc/models/model_registry.hpp"
#include "hapticloc/sim/swipe_simulator.hpp"

namespace hapticloc {

namespace {
namespace fs = std::filesystem;
using json = nlohmann::json;

// Lower bound of the memory traffic of one filter step per particle (docs/performance.md): the filter
// reads and writes the state (2 x 16 B), the log-weight (2 x 8 B) and the resampling index
// (2 x 8 B); the model reads the state (16 B) and writes one log-likelihood (8 B). A row adds the
// model records its lattice nodes read (node_bytes_per_step).
constexpr double kBytesPerParticleStep = 88.0;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

MatrixCorpus synthetic(const std::string& name, const std::string& description,
                       const std::function<void(sim::SyntheticCorpusConfig&)>& edit) {
  MatrixCorpus c;
  c.name = name;
  c.simulated = false;
  c.seed = 1;
  edit(c.synthetic);
  c.description = description;
  return c;
}

// A removed-on-exit temporary directory unless the caller named one.
struct WorkDir {
  fs::path path;
  bool owned = false;
  explicit WorkDir(const std::string& given) {
    if (!given.empty()) {
      path = given;
      fs::create_directories(path);
      return;
    }
    std::random_device rd;
    path = fs::temp_directory_path() / ("hapticloc-bench-" + std::to_string(rd()) + std::to_string(rd()));
    fs::create_directories(path);
    owned = true;
  }
  ~WorkDir() {
    std::error_code ec;
    if (owned) fs::remove_all(path, ec);
  }
  WorkDir(const WorkDir&) = delete;
  WorkDir& operator=(const WorkDir&) = delete;
};

json row_json(const std::string& corpus, const FilterBenchRow& r, const std::map<std::size_t, double>& bandwidth) {
  const double per_step = r.steps > 0 ? r.seconds / static_cast<double>(r.steps) : 0.0;
  const double model_per_step = r.steps > 0 ? r.model_seconds / static_cast<double>(r.steps) : 0.0;
  json j = {{"corpus", corpus},
            {"model", r.model},
            {"particles", r.particles},
            {"path", r.lattice ? "lattice" : "exact"},
            {"threads", r.threads},
            {"steps", r.steps},
            {"seconds", r.seconds},
            {"updates_per_s", r.updates_per_s},
            {"step_ms", 1e3 * per_step},
            {"model_ms", 1e3 * model_per_step},
            {"filter_ms", 1e3 * std::max(0.0, per_step - model_per_step)},
            {"model_share", r.seconds > 0 ? r.model_seconds / r.seconds : 0.0},
            {"node_bytes_per_step", r.node_bytes_per_step},
            {"runs", r.run_updates_per_s}};
  if (r.cold_step_seconds > 0.0) j["cold_step_ms"] = 1e3 * r.cold_step_seconds;
  const auto bw = bandwidth.find(r.particles);
  if (bw != bandwidth.end() && bw->second > 0 && per_step > 0)
    j["bandwidth_fraction"] =
        (kBytesPerParticleStep * static_cast<double>(r.particles) + r.node_bytes_per_step) / bw->second / per_step;
  return j;
}

std::string key(const json& r) {
  return r["model"].get<std::string>() + "|" + std::to_string(r["particles"].get<std::size_t>()) + "|" +
         r.value("path", std::string("baseline"));
}

}  // namespace

std::vector<MatrixCorpus> matrix_corpora(const BenchMatrixConfig& cfg) {
  std::vector<MatrixCorpus> out;
  for (const auto& f : cfg.features)
    for (std::uint64_t s : cfg.seeds) {
      MatrixCorpus c;
      c.name = f + "-s" + std::to_string(s);
      c.simulated = true;
      c.feature = f;
      c.seed = s;
      c.description = "simulator: " + f + ", seed " + std::to_string(s) + " (3 prop + 2 x 8 tactile, 2.25 in, inch)";
      out.push_back(std::move(c));
    }
  if (cfg.synthetic) {
    using C = sim::SyntheticCorpusConfig;
    out.push_back(synthetic("syn-base", "2.25 x 2.25 in, 3 prop + 2 x 8 tactile, inch, scale 1", [](C&) {}));
    out.push_back(synthetic("syn-0.5in", "0.5 x 0.5 in", [](C& c) { c.extent_x = c.extent_y = 0.5; }));
    out.push_back(synthetic("syn-6in", "6 x 6 in", [](C& c) { c.extent_x = c.extent_y = 6.0; }));
    out.push_back(synthetic("syn-issue8", "2.25 x 2.28 in, 25,116 pairs (the issue's corpus shape)", [](C& c) {
      c.extent_y = 2.28;
      c.pairs = 25116;
    }));
    out.push_back(synthetic("syn-tact1", "1 tactile channel (1 sensor x 1), 3 prop", [](C& c) {
      c.tactile_sensors = 1;
      c.channels_per_sensor = 1;
    }));
    out.push_back(synthetic("syn-tact64", "64 tactile channels (4 sensors x 16), 6 prop", [](C& c) {
      c.tactile_sensors = 4;
      c.channels_per_sensor = 16;
      c.proprio_channels = 6;
    }));
    out.push_back(synthetic("syn-1x64", "64 tactile channels on one sensor, 3 prop", [](C& c) {
      c.tactile_sensors = 1;
      c.channels_per_sensor = 64;
    }));
    out.push_back(synthetic("syn-prop0", "0 prop (tactile models only), 2 x 8 tactile", [](C& c) { c.proprio_channels = 0; }));
    out.push_back(synthetic("syn-prop6", "6 prop, 2 x 8 tactile", [](C& c) { c.proprio_channels = 6; }));
    out.push_back(synthetic("syn-mm", "files in mm", [](C& c) { c.unit = "mm"; }));
    out.push_back(synthetic("syn-m", "files in m", [](C& c) { c.unit = "m"; }));
    out.push_back(synthetic("syn-scale1e3", "values x 1000 + 250", [](C& c) {
      c.value_scale = 1000.0;
      c.value_offset = 250.0;
    }));
    out.push_back(synthetic("syn-scale1e-3", "values x 0.001 - 0.5", [](C& c) {
      c.value_scale = 0.001;
      c.value_offset = -0.5;
    }));
  }
  if (!cfg.only.empty()) {
    std::vector<MatrixCorpus> kept;
    for (auto& c : out)
      if (std::find(cfg.only.begin(), cfg.only.end(), c.name) != cfg.only.end()) kept.push_back(std::move(c));
    for (const auto& n : cfg.only)
      if (std::none_of(kept.begin(), kept.end(), [&](const MatrixCorpus& c) { return c.name == n; }))
        throw ConfigError("bench matrix: no corpus named '" + n + "' (names are <feature>-s<seed> and syn-*)");
    out = std::move(kept);
  }
  return out;
}

sim::SyntheticData make_matrix_corpus(const MatrixCorpus& c, bool quick) {
  if (c.simulated) {
    sim::SimConfig sc;
    sc.feature = c.feature;
    if (quick) {
      sc.protocol.train_scans = 1;
      sc.protocol.test_swipes = 2;
    }
    auto d = sim::simulate(sc, c.seed);
    return {std::move(d.train), std::move(d.test)};
  }
  sim::SyntheticCorpusConfig s = c.synthetic;
  if (quick) {
    s.pairs = std::min<std::size_t>(s.pairs, 1500);
    s.test_swipes = 2;
  }
  return sim::synthetic_corpus(s, c.seed);
}

MapBuildTiming time_map_build(std::size_t pairs, const std::vector<std::string>& models, const ModelConfig& model) {
  sim::SyntheticCorpusConfig s;
  s.pairs = pairs;
  s.test_swipes = 1;
  MapBuildTiming t;
  t.pairs = pairs;
  {
    const Corpus train = sim::synthetic_corpus(s, 1).train;
    t.peak_reset = reset_peak_rss();
    const auto t0 = std::chrono::steady_clock::now();
    MapConfig mc;
    mc.k = std::min(model.k, pairs);
    const auto map = HapticMap::build(train, mc);
    t.map_seconds = seconds_since(t0);
    for (const auto& name : models) {
      const auto t1 = std::chrono::steady_clock::now();
      const auto m = make_model(name, map, model);
      t.model_seconds.emplace_back(name, seconds_since(t1));
    }
    t.peak_rss_bytes = peak_rss_bytes();
  }
  return t;
}

json worst_cases(const json& rows) {
  std::map<std::string, json> worst;
  for (const auto& r : rows) {
    const std::string k = key(r);
    const double v = r["updates_per_s"].get<double>();
    auto it = worst.find(k);
    if (it == worst.end() || v < it->second["updates_per_s"].get<double>()) {
      json w = {{"model", r["model"]}, {"particles", r["particles"]}, {"path", r.value("path", std::string("baseline"))},
                {"threads", r.value("threads", 1)}, {"updates_per_s", v}, {"corpus", r["corpus"]},
                {"node_bytes_per_step", r.value("node_bytes_per_step", 0.0)}};
      worst[k] = w;
    }
  }
  json out = json::array();
  for (auto& [k, w] : worst) out.push_back(w);
  return out;
}

namespace {
// Worst cases, ratios and the agreement verdict of the rows in `out` so far.
void summarize(json& out) {
  out["worst_case"] = worst_cases(out["rows"]);
  out["baseline_worst_case"] = worst_cases(out["baseline_rows"]);
  // Ours over the baseline per (corpus, model, particles), and the worst ratio per model and count.
  std::map<std::string, double> base;
  for (const auto& b : out["baseline_rows"])
    base[b["corpus"].get<std::string>() + "|" + b["model"].get<std::string>() + "|" +
         std::to_string(b["particles"].get<std::size_t>())] = b["updates_per_s"].get<double>();
  json ratios = json::array();
  std::map<std::string, json> worst_ratio;
  for (const auto& r : out["rows"]) {
    const auto it = base.find(r["corpus"].get<std::string>() + "|" + r["model"].get<std::string>() + "|" +
                              std::to_string(r["particles"].get<std::size_t>()));
    if (it == base.end() || !(it->second > 0)) continue;
    const double ratio = r["updates_per_s"].get<double>() / it->second;
    ratios.push_back({{"corpus", r["corpus"]}, {"model", r["model"]}, {"particles", r["particles"]},
                      {"path", r["path"]}, {"ours_updates_per_s", r["updates_per_s"]},
                      {"baseline_updates_per_s", it->second}, {"ratio", ratio}});
    const std::string k = key(r);
    if (!worst_ratio.count(k) || ratio < worst_ratio[k]["ratio"].get<double>())
      worst_ratio[k] = {{"model", r["model"]}, {"particles", r["particles"]}, {"path", r["path"]},
                        {"ratio", ratio}, {"corpus", r["corpus"]}};
  }
  out["ratios"] = ratios;
  out["worst_ratio"] = json::array();
  for (auto& [k, w] : worst_ratio) out["worst_ratio"].push_back(w);
  // The lattice's largest 95th-percentile error per model over the corpora, and where.
  std::map<std::string, json> worst_error;
  for (const auto& a : out["lattice_agreement"]) {
    const std::string m = a["model"].get<std::string>();
    if (!worst_error.count(m) || a["p95"].get<double>() > worst_error[m]["p95"].get<double>()) worst_error[m] = a;
  }
  out["worst_lattice_agreement"] = json::array();
  for (auto& [m, a] : worst_error) out["worst_lattice_agreement"].push_back(a);
  bool agree = true;
  for (const auto& a : out["agreement"]) agree = agree && a.value("ok", false);
  out["baseline_agrees"] = agree && out["baseline_errors"].empty();
}
}  // namespace

json bench_matrix(const BenchMatrixConfig& cfg, const std::function<void(const MatrixProgress&)>& progress,
                  const std::function<void(const json&)>& checkpoint) {
  if (cfg.bench.models.empty()) throw ConfigError("bench matrix: no model named");
  const auto names = model_names();
  for (const auto& m : cfg.bench.models)
    if (std::find(names.begin(), names.end(), m) == names.end()) throw ConfigError("bench matrix: unknown model '" + m + "'");
  for (std::size_t n : cfg.bench.particles)
    if (n == 0) throw ConfigError("bench matrix: particle counts must be > 0");
  if (cfg.bench.steps == 0) throw ConfigError("bench matrix: steps must be > 0");
  const auto corpora = matrix_corpora(cfg);
  if (corpora.empty()) throw ConfigError("bench matrix: no corpus selected");
  const auto t_start = std::chrono::steady_clock::now();
  WorkDir dir(cfg.work_dir);
  const bool python = !cfg.python.empty();
  const std::size_t paths = cfg.bench.exact_baseline ? 2 : 1;
  const std::size_t per_corpus = cfg.bench.models.size() * cfg.bench.particles.size() * (paths + (python ? 1 : 0));
  MatrixProgress p;
  p.total = corpora.size() * per_corpus;
  auto report = [&](const std::string& what) {
    p.what = what;
    if (progress) progress(p);
  };

  json out = {{"rows", json::array()},       {"baseline_rows", json::array()}, {"agreement", json::array()},
              {"skipped", json::array()},    {"baseline_errors", json::array()}, {"corpora", json::array()},
              {"map_builds", json::array()}, {"lattice_agreement", json::array()}};
  LatticeAgreementConfig ac = cfg.agreement_config;  // quick runs: 3 rows of 60 states
  if (cfg.quick) ac.rows = std::min<std::size_t>(ac.rows, 3), ac.states_per_row = std::min<std::size_t>(ac.states_per_row, 60);
  out["config"] = {{"models", cfg.bench.models},
                   {"particles", cfg.bench.particles},
                   {"steps", cfg.bench.steps},
                   {"max_seconds", cfg.bench.max_seconds},
                   {"repeats", cfg.bench.repeats},
                   {"quick", cfg.quick},
                   {"only", cfg.only},
                   {"features", cfg.features},
                   {"seeds", cfg.seeds},
                   {"synthetic", cfg.synthetic},
                   {"state_grid", cfg.bench.model.state_grid},
                   {"python", cfg.python},
                   {"baseline_tolerance", cfg.baseline_tolerance},
                   {"baseline_max_seconds", cfg.baseline_max_seconds},
                   {"baseline_only", cfg.baseline_only},
                   {"agreement", cfg.agreement},
                   {"agreement_rows", ac.rows},
                   {"agreement_states_per_row", ac.states_per_row},
                   {"agreement_window_nats", ac.window_nats}};

  // The hardware bound first, on a quiet process: streaming bandwidth at the DRAM size and at each
  // particle count's working set (kBytesPerParticleStep per particle, over the triad's 3 arrays).
  std::map<std::size_t, double> bandwidth;
  json hw = {{"bytes_per_particle_step", kBytesPerParticleStep}, {"cpus_allowed", cpus_allowed()},
             {"vector_math", vector_math_backend()},
             {"bandwidth", json::array()}};
  if (cfg.measure_bandwidth) {
    report("memory bandwidth");
    const auto dram = measure_memory_bandwidth(cfg.bandwidth_bytes);
    hw["bandwidth"].push_back({{"what", "dram"}, {"array_bytes", dram.array_bytes}, {"bytes_per_s", dram.bytes_per_s}});
    hw["dram_bytes_per_s"] = dram.bytes_per_s;
    for (std::size_t n : cfg.bench.particles) {
      const auto bytes = static_cast<std::size_t>(kBytesPerParticleStep * static_cast<double>(n) / 3.0);
      const auto b = measure_memory_bandwidth(std::max<std::size_t>(bytes, 4096));
      hw["bandwidth"].push_back({{"what", "working set of " + std::to_string(n) + " particles"},
                                 {"particles", n},
                                 {"array_bytes", b.array_bytes},
                                 {"bytes_per_s", b.bytes_per_s}});
      bandwidth[n] = b.bytes_per_s;
    }
  }
  out["hardware"] = hw;

  for (std::size_t pairs : cfg.build_pairs) {
    report("map build, " + std::to_string(pairs) + " pairs");
    const MapBuildTiming t = time_map_build(pairs, cfg.bench.models, cfg.bench.model);
    json m = {{"pairs", t.pairs},
              {"map_seconds", t.map_seconds},
              {"peak_rss_bytes", t.peak_rss_bytes},
              {"peak_reset", t.peak_reset},
              {"models", json::array()}};
    double total = t.map_seconds;
    for (const auto& [name, s] : t.model_seconds) {
      m["models"].push_back({{"model", name}, {"seconds", s}});
      total += s;
    }
    m["total_seconds"] = total;
    out["map_builds"].push_back(m);
  }

  ModelConfig exact = cfg.bench.model;
  exact.state_grid = 0.0;
  for (const auto& c : corpora) {
    report(c.name + ": generating and training");
    const std::size_t done_before = p.done;
    const auto t_corpus = std::chrono::steady_clock::now();
    const auto data = make_matrix_corpus(c, cfg.quick);
    const std::string unit = c.simulated ? std::string("inch") : c.synthetic.unit;
    const fs::path cdir = dir.path / c.name;
    fs::create_directories(cdir);
    const std::string train_csv = (cdir / "train.csv").string(), log_csv = (cdir / "test.csv").string();
    sim::write_synthetic(train_csv, data.train, unit);
    sim::write_synthetic(log_csv, data.test, unit);
    // Trained from the files as a user would: the unit conversion is part of the path measured.
    const auto t0 = std::chrono::steady_clock::now();
    CorpusReadOptions tro;
    tro.require_state = true;
    const Corpus train = read_corpus(train_csv, tro);
    MapConfig mc;
    mc.k = std::min(cfg.bench.model.k, train.size());
    const auto map = HapticMap::build(train, mc);
    const double train_seconds = seconds_since(t0);
    CorpusReadOptions lro;
    lro.expected = map->channels();
    const Corpus log = read_corpus(log_csv, lro);
    const Box2 b = map->bounds();
    out["corpora"].push_back({{"name", c.name},
                              {"description", c.description},
                              {"unit", unit},
                              {"pairs", train.size()},
                              {"log_rows", log.size()},
                              {"channels", map->channels().size()},
                              {"extent", {b.width(), b.height()}},
                              {"train_seconds", train_seconds}});

    std::vector<std::string> models;
    for (const auto& name : cfg.bench.models) {
      try {
        (void)make_model(name, map, exact);
        models.push_back(name);
      } catch (const ConfigError& e) {
        out["skipped"].push_back({{"corpus", c.name}, {"model", name}, {"reason", e.what()}});
        p.done += cfg.bench.particles.size() * (paths + (python ? 1 : 0));
      }
    }
    if (models.empty()) {
      p.done = done_before + per_corpus;
      continue;
    }
    FilterBenchConfig bc = cfg.bench;
    bc.models = models;
    const std::size_t done_ours = p.done;
    // Names the measurement that runs next (bench_filter's order: model, count, lattice then exact).
    auto next = [&](std::size_t i) {
      const std::size_t per_model = bc.particles.size() * paths;
      if (i >= models.size() * per_model) return c.name + ": filter done";
      return c.name + ": " + models[i / per_model] + " x " + std::to_string(bc.particles[(i % per_model) / paths]) +
             (paths == 2 && i % 2 == 1 ? " (exact)" : " (lattice)");
    };
    report(next(0));
    const FilterBenchResult r = bench_filter(map, log, bc, [&](std::size_t done, std::size_t) {
      p.done = done_ours + done;
      report(next(done));
    });
    for (const auto& row : r.rows) out["rows"].push_back(row_json(c.name, row, bandwidth));

    const bool run_baseline = python && (cfg.baseline_only.empty() || std::find(cfg.baseline_only.begin(),
                                                                                 cfg.baseline_only.end(), c.name) !=
                                                                           cfg.baseline_only.end());
    if (run_baseline) {
      report(c.name + ": python baseline");
      PythonBaselineRequest req;
      req.python = cfg.python;
      req.script = cfg.baseline_script;
      req.train_csv = train_csv;
      req.log_csv = log_csv;
      req.reference_csv = (cdir / "reference.csv").string();
      req.out_json = (cdir / "baseline.json").string();
      req.models = models;
      req.particles = cfg.bench.particles;
      req.steps = cfg.bench.steps;
      req.max_seconds = cfg.baseline_max_seconds;
      req.tolerance = cfg.baseline_tolerance;
      req.model = cfg.bench.model;
      req.filter = cfg.bench.localizer.filter;
      try {
        write_reference_loglik(req.reference_csv, map, log, models, exact);
        const json b = run_python_baseline(req);
        json a = b["agreement"];
        a["corpus"] = c.name;
        out["baseline_versions"] = {{"numpy", b.value("numpy", "")}, {"scipy", b.value("scipy", "")}};
        out["agreement"].push_back(a);
        for (json row : b.value("rows", json::array())) {
          row["corpus"] = c.name;
          out["baseline_rows"].push_back(row);
        }
      } catch (const std::runtime_error& e) {  // ConfigError, InputError: reported, the matrix goes on
        out["baseline_errors"].push_back({{"corpus", c.name}, {"error", e.what()}});
      }
    }
    // The lattice's error on this corpus beside its speed (eval/lattice_agreement.hpp).
    if (cfg.agreement && cfg.bench.model.state_grid != 0.0) {
      report(c.name + ": lattice against exact");
      for (const auto& name : models)
        if (const auto a = lattice_agreement(name, map, cfg.bench.model, log, ac)) {
          json j = to_json(*a);
          j["corpus"] = c.name;
          out["lattice_agreement"].push_back(j);
        }
    }
    p.done = done_before + per_corpus;
    out["corpora"].back()["seconds"] = seconds_since(t_corpus);  // everything for this corpus, baseline included
    report(c.name + ": done");
    if (checkpoint) {
      summarize(out);
      out["complete"] = false;
      out["seconds"] = seconds_since(t_start);
      checkpoint(out);
    }
  }

  summarize(out);
  out["complete"] = true;
  out["seconds"] = seconds_since(t_start);
  return out;
}

}  // namespace hapticloc
