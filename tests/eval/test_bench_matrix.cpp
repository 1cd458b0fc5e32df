// The benchmark matrix on a tiny configuration: one JSON row per (corpus, model, particles, path),
// inapplicable models listed as skipped, the worst case is the minimum over corpora, and the
// NumPy/SciPy baseline agrees with our exact path (and its check does fail on a wrong reference).
// Nothing here depends on how fast the machine is: counts and structure only.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <set>

#include "hapticloc/core/error.hpp"
#include "hapticloc/eval/bench_matrix.hpp"
#include "hapticloc/eval/python_baseline.hpp"
#include "hapticloc/io/corpus.hpp"
#include "hapticloc/models/model_registry.hpp"
#include "hapticloc/sim/synthetic_corpus.hpp"
#include "support/test_support.hpp"

namespace hapticloc {
namespace {

constexpr const char* kPython = "/usr/bin/python3";
const std::string kScript = std::string(HAPTICLOC_SOURCE_DIR) + "/bench/baseline.py";

#define SKIP_WITHOUT_NUMPY()                                                                                    \
  if (!python_has_numpy_scipy(kPython))                                                                         \
  GTEST_SKIP() << kPython << " cannot import numpy and scipy: install python3-numpy and python3-scipy "          \
                             "(scripts/setup.sh does) to run the baseline agreement test"

BenchMatrixConfig tiny() {
  BenchMatrixConfig c;
  c.features = {"bump"};
  c.seeds = {2};
  c.only = {"bump-s2", "syn-prop0", "syn-mm"};
  c.quick = true;
  c.bench.models = {"proprio", "tactile-gmm", "proprio+tactile-gmm-onoff"};
  c.bench.particles = {8, 30};
  c.bench.steps = 4;
  c.bench.model.state_grid = 0.05;  // a coarse lattice: cheap model construction (also under ASan)
  c.build_pairs = {400};
  c.bandwidth_bytes = 1 << 16;
  return c;
}

TEST(BenchMatrix, CorporaSpanTheIssuesMatrix) {
  BenchMatrixConfig c;
  const auto all = matrix_corpora(c);
  std::set<std::string> names;
  double min_extent = 1e9, max_extent = 0;
  std::size_t max_tact = 0, min_prop = 99, max_prop = 0, min_tact = 99;
  std::set<std::string> units;
  for (const auto& m : all) {
    names.insert(m.name);
    if (m.simulated) continue;
    min_extent = std::min(min_extent, m.synthetic.extent_x);
    max_extent = std::max(max_extent, m.synthetic.extent_x);
    const std::size_t tact = m.synthetic.tactile_sensors * m.synthetic.channels_per_sensor;
    min_tact = std::min(min_tact, tact);
    max_tact = std::max(max_tact, tact);
    min_prop = std::min(min_prop, m.synthetic.proprio_channels);
    max_prop = std::max(max_prop, m.synthetic.proprio_channels);
    units.insert(m.synthetic.unit);
  }
  EXPECT_EQ(names.size(), all.size());  // names are unique
  for (const char* f : {"bump", "snap", "grommet"})
    for (int s = 1; s <= 10; ++s) EXPECT_TRUE(names.count(std::string(f) + "-s" + std::to_string(s))) << f << s;
  EXPECT_EQ(min_extent, 0.5);
  EXPECT_EQ(max_extent, 6.0);
  EXPECT_EQ(min_tact, 1u);
  EXPECT_EQ(max_tact, 64u);
  EXPECT_EQ(min_prop, 0u);
  EXPECT_EQ(max_prop, 6u);
  EXPECT_TRUE(units.count("mm") && units.count("m") && units.count("inch"));
  c.only = {"no-such-corpus"};
  EXPECT_THROW(matrix_corpora(c), ConfigError);
}

TEST(BenchMatrix, WorstCaseIsTheMinimumOverCorpora) {
  const nlohmann::json rows = nlohmann::json::parse(R"([
    {"corpus": "a", "model": "m", "particles": 75, "path": "lattice", "updates_per_s": 50.0},
    {"corpus": "b", "model": "m", "particles": 75, "path": "lattice", "updates_per_s": 20.0},
    {"corpus": "c", "model": "m", "particles": 75, "path": "lattice", "updates_per_s": 90.0},
    {"corpus": "a", "model": "m", "particles": 75, "path": "exact", "updates_per_s": 5.0},
    {"corpus": "b", "model": "n", "particles": 75, "path": "lattice", "updates_per_s": 7.0}])");
  const auto w = worst_cases(rows);
  ASSERT_EQ(w.size(), 3u);
  for (const auto& x : w)
    if (x["model"] == "m" && x["path"] == "lattice") {
      EXPECT_EQ(x["updates_per_s"], 20.0);
      EXPECT_EQ(x["corpus"], "b");
    }
}

TEST(BenchMatrix, TinyMatrixHasEveryRowAndItsWorstCase) {
  BenchMatrixConfig c = tiny();
  std::size_t last_done = 0, total = 0;
  std::vector<nlohmann::json> checkpoints;
  const auto j = bench_matrix(
      c,
      [&](const MatrixProgress& p) {
        EXPECT_GE(p.done, last_done);  // progress only moves forward
        last_done = p.done;
        total = p.total;
      },
      [&](const nlohmann::json& partial) { checkpoints.push_back(partial); });
  EXPECT_EQ(last_done, total);
  // A checkpoint after every corpus, each with the corpora done so far, marked incomplete.
  ASSERT_EQ(checkpoints.size(), 3u);
  for (std::size_t i = 0; i < checkpoints.size(); ++i) {
    EXPECT_EQ(checkpoints[i]["corpora"].size(), i + 1);
    EXPECT_FALSE(checkpoints[i]["complete"].get<bool>());
  }
  EXPECT_TRUE(j["complete"].get<bool>());
  ASSERT_EQ(j["corpora"].size(), 3u);
  // syn-prop0 has no proprioceptive channel: the two proprio models are skipped there, with the reason.
  ASSERT_EQ(j["skipped"].size(), 2u);
  for (const auto& s : j["skipped"]) {
    EXPECT_EQ(s["corpus"], "syn-prop0");
    EXPECT_EQ(s["model"].get<std::string>().rfind("proprio", 0), 0u);
    EXPECT_NE(s["reason"].get<std::string>().find("prop.*"), std::string::npos) << s["reason"];
  }
  // (3 corpora x 3 models - 2 skipped) x 2 counts x 2 paths.
  ASSERT_EQ(j["rows"].size(), 28u);
  std::set<std::string> keys;
  for (const auto& r : j["rows"]) {
    keys.insert(r["corpus"].get<std::string>() + r["model"].get<std::string>() + std::to_string(r["particles"].get<int>()) +
                r["path"].get<std::string>());
    EXPECT_GE(r["steps"].get<int>(), 3);
    EXPECT_LE(r["steps"].get<int>(), 4);
    EXPECT_EQ(r["threads"], 1);
    EXPECT_GT(r["updates_per_s"].get<double>(), 0.0);
    EXPECT_GE(r["model_share"].get<double>(), 0.0);
    EXPECT_LE(r["model_share"].get<double>(), 1.0);
    EXPECT_TRUE(r.contains("bandwidth_fraction"));
  }
  EXPECT_EQ(keys.size(), 28u);  // no row twice
  // Worst case: one entry per (model, particles, path), the minimum of its rows.
  ASSERT_EQ(j["worst_case"].size(), 3u * 2u * 2u);
  for (const auto& w : j["worst_case"]) {
    double min = 1e300;
    for (const auto& r : j["rows"])
      if (r["model"] == w["model"] && r["particles"] == w["particles"] && r["path"] == w["path"])
        min = std::min(min, r["updates_per_s"].get<double>());
    EXPECT_EQ(w["updates_per_s"].get<double>(), min);
  }
  // The lattice's error beside its speed: one entry per (corpus, model) measured, 3 rows of 60 states
  // (quick), and per model the largest 95th percentile over the corpora.
  ASSERT_EQ(j["lattice_agreement"].size(), 7u);
  std::map<std::string, double> worst_p95;
  for (const auto& a : j["lattice_agreement"]) {
    EXPECT_EQ(a["states"].get<std::size_t>(), 3u * 60u) << a;
    EXPECT_GT(a["weighted"].get<std::size_t>(), 0u) << a;
    EXPECT_LE(a["weighted"].get<std::size_t>(), a["states"].get<std::size_t>()) << a;
    EXPECT_LE(a["median"].get<double>(), a["p95"].get<double>()) << a;
    EXPECT_LE(a["p95"].get<double>(), a["max"].get<double>()) << a;
    EXPECT_EQ(a["spacing"].get<double>(), 0.05) << a;
    const std::string m = a["model"].get<std::string>();
    worst_p95[m] = std::max(worst_p95[m], a["p95"].get<double>());
  }
  ASSERT_EQ(j["worst_lattice_agreement"].size(), 3u);
  for (const auto& w : j["worst_lattice_agreement"]) EXPECT_EQ(w["p95"].get<double>(), worst_p95[w["model"].get<std::string>()]) << w;
  ASSERT_EQ(j["map_builds"].size(), 1u);
  EXPECT_EQ(j["map_builds"][0]["pairs"], 400);
  EXPECT_EQ(j["map_builds"][0]["models"].size(), 3u);
  EXPECT_GT(j["map_builds"][0]["peak_rss_bytes"].get<double>(), 0.0);
  EXPECT_GT(j["hardware"]["dram_bytes_per_s"].get<double>(), 0.0);
  EXPECT_TRUE(j["baseline_rows"].empty());  // no python configured
  for (const auto& k : j["corpora"]) EXPECT_GE(k["seconds"].get<double>(), k["train_seconds"].get<double>());
  // The mm corpus was written in mm and trained back to inches.
  for (const auto& k : j["corpora"])
    if (k["name"] == "syn-mm") {
      EXPECT_EQ(k["unit"], "mm");
      EXPECT_NEAR(k["extent"][0].get<double>(), 2.25, 0.05);
    }
}

TEST(BenchMatrix, NumpyBaselineAgreesWithTheExactPathAndIsTimedBesideOurs) {
  SKIP_WITHOUT_NUMPY();
  BenchMatrixConfig c = tiny();
  c.only = {"bump-s2", "syn-m", "syn-prop0"};
  c.bench.models = model_names();
  c.bench.particles = {8};
  c.bench.steps = 3;
  c.build_pairs.clear();
  c.measure_bandwidth = false;
  c.python = kPython;
  c.baseline_script = kScript;
  const auto j = bench_matrix(c);
  EXPECT_TRUE(j["baseline_errors"].empty()) << j["baseline_errors"].dump(2);
  ASSERT_EQ(j["agreement"].size(), 3u);
  for (const auto& a : j["agreement"]) {
    EXPECT_TRUE(a["ok"].get<bool>()) << a.dump(2);
    EXPECT_GT(a["checked"].get<int>(), 100);
    EXPECT_LE(a["max_rel_err"].get<double>(), 1e-8);
  }
  EXPECT_TRUE(j["baseline_agrees"].get<bool>());
  // One baseline row per (corpus, applicable model, count): 6 + 6 + 2 tactile-only models on syn-prop0.
  EXPECT_EQ(j["baseline_rows"].size(), 14u);
  for (const auto& b : j["baseline_rows"]) {
    EXPECT_GE(b["steps"].get<int>(), 2);
    EXPECT_GT(b["updates_per_s"].get<double>(), 0.0);
  }
  EXPECT_EQ(j["ratios"].size(), 2u * 14u);  // lattice and exact rows, each against its baseline
  EXPECT_FALSE(j["worst_ratio"].empty());
}

TEST(BenchMatrix, BaselineCheckFailsOnAWrongReference) {
  SKIP_WITHOUT_NUMPY();
  testing::TempDir dir;
  sim::SyntheticCorpusConfig sc;
  sc.pairs = 800;
  sc.test_swipes = 1;
  const auto d = sim::synthetic_corpus(sc, 9);
  sim::write_synthetic(dir.file("train.csv"), d.train, "inch");
  sim::write_synthetic(dir.file("test.csv"), d.test, "inch");
  CorpusReadOptions train_ro;  // fields set by name: designated initializers would warn on every later field
  train_ro.require_state = true;
  const auto map = HapticMap::build(read_corpus(dir.file("train.csv"), train_ro));
  CorpusReadOptions log_ro;
  log_ro.expected = map->channels();
  const Corpus log = read_corpus(dir.file("test.csv"), log_ro);
  write_reference_loglik(dir.file("ref.csv"), map, log, {"proprio+tactile-gmm"}, ModelConfig{});
  PythonBaselineRequest r;
  r.python = kPython;
  r.script = kScript;
  r.train_csv = dir.file("train.csv");
  r.log_csv = dir.file("test.csv");
  r.reference_csv = dir.file("ref.csv");
  r.out_json = dir.file("out.json");
  r.models = {"proprio+tactile-gmm"};
  r.particles = {5};
  r.steps = 2;
  const auto ok = run_python_baseline(r);
  EXPECT_TRUE(ok["agreement"]["ok"].get<bool>()) << ok["agreement"].dump();
  // Shift one reference value by 1e-3: the check must catch it and time nothing.
  std::string text = testing::read_text(dir.file("ref.csv"));
  const auto line2 = text.find('\n', text.find('\n') + 1);
  const auto comma = text.rfind(',', line2);
  const double v = std::stod(text.substr(comma + 1, line2 - comma - 1));
  text = text.substr(0, comma + 1) + std::to_string(v + 1e-3 * std::max(1.0, std::abs(v))) + text.substr(line2);
  testing::write_text(dir.file("ref.csv"), text);
  const auto bad = run_python_baseline(r);
  EXPECT_FALSE(bad["agreement"]["ok"].get<bool>());
  EXPECT_EQ(bad["agreement"]["failed"], 1);
  EXPECT_TRUE(bad["rows"].empty());
}

}  // namespace
}  // namespace hapticloc
