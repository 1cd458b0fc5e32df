// End-to-end through the built CLI: simulate -> train -> evaluate/localize, as a user runs it.
#include <fcntl.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "support/cli_support.hpp"
#include "support/test_support.hpp"

namespace hapticloc {
namespace {

using testing::read_text;
using testing::run_cli;
using testing::TempDir;

std::size_t count_lines(const std::string& s) {
  std::size_t n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

class BumpPipeline : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    const auto d = dir_->path().string();
    auto r = run_cli("simulate --feature bump --seed 3 --out '" + d + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    r = run_cli("train --corpus '" + d + "/train.csv' --out '" + d + "/map.hlmap'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string path(const std::string& f) { return dir_->file(f); }
  static TempDir* dir_;
};
TempDir* BumpPipeline::dir_ = nullptr;

TEST_F(BumpPipeline, ProprioceptionLocalizesTheBumpFarBelowThePrior) {
  // The paper's first finding (Section III-C, Fig. 6d): proprioception alone briefly reaches ~0.25 in.
  const auto r = run_cli("evaluate --map '" + path("map.hlmap") + "' --log '" + path("test.csv") + "' --out '" +
                         path("eval") + "' --models proprio --seed 5");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(read_text(path("eval/summary.json")));
  EXPECT_EQ(j["feature"], "bump");
  EXPECT_EQ(j["test_swipes"], 20);
  const auto& m = j["models"]["proprio"];
  const double min_err = m["min_mean_error"], prior = m["prior_mean_error"], window = m["window_mean_error"];
  EXPECT_LT(min_err, 0.3);
  EXPECT_GT(prior, 0.45);
  EXPECT_LT(min_err, 0.5 * prior);
  EXPECT_LT(window, prior);
  EXPECT_LE(std::abs(static_cast<double>(m["min_at"])), 0.6) << "the minimum should fall near the feature";
  // curve.csv has the documented header and one row per bin.
  const std::string curve = read_text(path("eval/curve.csv"));
  EXPECT_EQ(curve.substr(0, curve.find('\n')), "model,position,mean_error,mean_variance,prior_error,steps,swipes");
  EXPECT_GT(count_lines(curve), 20u);
}

TEST_F(BumpPipeline, EvaluateIsReproducibleFromItsSeedAndIndependentOfThreads) {
  const std::string base = "evaluate --quiet --map '" + path("map.hlmap") + "' --log '" + path("test.csv") + "' --models proprio";
  ASSERT_EQ(run_cli(base + " --seed 9 --threads 1 --out '" + path("r1") + "'").exit_code, 0);
  ASSERT_EQ(run_cli(base + " --seed 9 --threads 2 --out '" + path("r2") + "'").exit_code, 0);
  ASSERT_EQ(run_cli(base + " --seed 10 --threads 2 --out '" + path("r3") + "'").exit_code, 0);
  EXPECT_EQ(read_text(path("r1/curve.csv")), read_text(path("r2/curve.csv")));
  EXPECT_NE(read_text(path("r1/curve.csv")), read_text(path("r3/curve.csv")));
}

// Speed is measured, not asserted: what is checked is that every measurement ran and is reported,
// with its baseline, and that the log's sample rate is the simulator's (1.3 in/s / 0.011 in).
TEST_F(BumpPipeline, BenchReportsEveryMeasurementWithItsBaseline) {
  const auto r = run_cli("bench --map '" + path("map.hlmap") + "' --log '" + path("test.csv") +
                         "' --models proprio,tactile-gmm --particle-counts 75,500 --steps 20 --json '" + path("bench.json") + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(read_text(path("bench.json")));
  EXPECT_NEAR(static_cast<double>(j["log_rows_per_s"]), 1.3 / 0.011, 0.5);
  ASSERT_EQ(j["rows"].size(), 8u);  // 2 models x 2 counts x (lattice, exact)
  int exact = 0;
  for (const auto& row : j["rows"]) {
    // --max-seconds (default 5) may cut a measurement short on a loaded machine, after >= 3 steps;
    // either it ran every step or it stopped because its budget was spent: true at any speed.
    const int steps = row["steps"];
    EXPECT_GE(steps, 3);
    EXPECT_LE(steps, 20);
    if (steps < 20) {
      EXPECT_GT(static_cast<double>(row["seconds"]), 5.0);
    }
    EXPECT_LE(static_cast<double>(row["model_seconds"]), static_cast<double>(row["seconds"]));
    EXPECT_GT(static_cast<double>(row["updates_per_s"]), 0.0);
    exact += row["path"] == "exact";
  }
  EXPECT_EQ(exact, 4);
  // Each model's lattice against its exact path, at the states that could carry weight.
  ASSERT_EQ(j["lattice_agreement"].size(), 2u);
  for (const auto& a : j["lattice_agreement"]) {
    EXPECT_GT(a["weighted"].get<std::size_t>(), 0u) << a;
    EXPECT_LE(a["median"].get<double>(), a["p95"].get<double>()) << a;
  }
  EXPECT_NE(r.out.find("lattice against exact"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("x realtime"), std::string::npos);
  EXPECT_NE(r.out.find("tactile-gmm"), std::string::npos);
  const auto bad = run_cli("bench --map '" + path("map.hlmap") + "' --log '" + path("test.csv") + "' --particle-counts 75,0");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--particle-counts: '0' is out of range: the limit is [1, 10000000]"), std::string::npos) << bad.err;
}

TEST_F(BumpPipeline, LocalizeWritesOneRowPerInputRow) {
  const auto r = run_cli("localize --map '" + path("map.hlmap") + "' --log '" + path("test.csv") + "' --out -");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(count_lines(r.out), count_lines(read_text(path("test.csv"))));
  EXPECT_EQ(r.out.substr(0, r.out.find('\n')), "scan,swipe,t,mean_x,mean_y,cov_xx,cov_xy,cov_yy,trace,max_x,max_y,ess,skipped,log_evidence,resampled");
}

// Issue 13: each step's log-evidence and whether it re-drew particles; the particles every k-th row; a
// sidecar that replays the run.
TEST_F(BumpPipeline, LocalizeExportsEvidenceResamplingParticlesAndItsSettings) {
  const auto r = run_cli("localize --map '" + path("map.hlmap") + "' --log '" + path("test.csv") + "' --out '" +
                         path("est.csv") + "' --model proprio --seed 9 --particles 40 --particles-out '" +
                         path("particles.csv") + "' --particles-every 10");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream est(read_text(path("est.csv")));
  std::string line;
  std::getline(est, line);
  std::size_t rows = 0, resampled = 0, first_steps = 0;
  long last_swipe = -1;
  while (std::getline(est, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    ASSERT_EQ(f.size(), 15u) << line;
    const long swipe = std::stol(f[1]);
    const double evidence = std::stod(f[13]);
    EXPECT_TRUE(std::isfinite(evidence)) << line;
    const bool first = swipe != last_swipe;
    last_swipe = swipe;
    // The first step of a swipe starts from the prior: nothing to resample; every later step resamples.
    EXPECT_EQ(f[14], first ? "0" : "1") << line;
    first_steps += first;
    resampled += f[14] == "1";
    ++rows;
  }
  EXPECT_EQ(first_steps, 20u);
  EXPECT_EQ(resampled, rows - 20);
  // 40 particles after rows 0, 10, 20, ...
  const std::string particles = read_text(path("particles.csv"));
  EXPECT_EQ(particles.substr(0, particles.find('\n')), "row,scan,swipe,t,particle,x,y,log_weight");
  EXPECT_EQ(count_lines(particles) - 1, 40 * ((rows + 9) / 10));
  {
    std::istringstream ps(particles);
    std::getline(ps, line);
    std::size_t n = 0;
    while (std::getline(ps, line)) {
      const std::size_t row = std::stoul(line.substr(0, line.find(',')));
      EXPECT_EQ(row, (n / 40) * 10) << line;
      ++n;
    }
  }
  const auto j = nlohmann::json::parse(read_text(path("est.csv.json")));
  EXPECT_EQ(j["seed"], 9);
  EXPECT_EQ(j["model"], "proprio");
  EXPECT_EQ(j["hapticloc_version"], "0.1.0");
  EXPECT_EQ(j["filter_params"]["particles"], 40);
  EXPECT_EQ(j["filter_params"]["negligible_nats"], 60.0);  // the default margin of the cull, recorded
  EXPECT_EQ(j["model_params"]["k"], 30);
  EXPECT_EQ(j["rows"], rows);
  // Replaying with the sidecar's settings gives the same estimates.
  const auto again = run_cli("localize --map '" + path("map.hlmap") + "' --log '" + path("test.csv") + "' --out - --model " +
                             std::string(j["model"]) + " --seed " + std::to_string(static_cast<long>(j["seed"])) +
                             " --particles " + std::to_string(static_cast<long>(j["filter_params"]["particles"])));
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(again.out, read_text(path("est.csv")));
}

TEST_F(BumpPipeline, InfoDescribesTheMap) {
  const auto r = run_cli("info '" + path("map.hlmap") + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("pairs:"), std::string::npos);
  EXPECT_NE(r.out.find("prop.d_index_thumb"), std::string::npos);
}

// Reads from `fd` until `lines` newlines arrived or 20 s passed.
std::string read_lines(int fd, std::size_t lines) {
  std::string got;
  while (count_lines(got) < lines) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 20000) <= 0) break;
    char buf[4096];
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n <= 0) break;
    got.append(buf, static_cast<std::size_t>(n));
  }
  return got;
}

TEST_F(BumpPipeline, LocalizeAnswersEachRowBeforeTheNextIsSent) {
  // A robot writes one row and waits for the estimate: output row i must come before row i+1 is read.
  std::istringstream log(read_text(path("test.csv")));
  std::string header, row1, row2;
  std::getline(log, header);
  std::getline(log, row1);
  std::getline(log, row2);
  int in[2], out[2];
  ASSERT_EQ(::pipe(in), 0);
  ASSERT_EQ(::pipe(out), 0);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(in[0], 0);
    ::dup2(out[1], 1);
    ::close(in[1]);
    ::close(out[0]);
    const std::string map = path("map.hlmap");
    ::execl(HAPTICLOC_CLI, "hapticloc", "localize", "--map", map.c_str(), "--log", "-", "--out", "-", (char*)nullptr);
    ::_exit(127);
  }
  ::close(in[0]);
  ::close(out[1]);
  const std::string first = header + "\n" + row1 + "\n";
  ASSERT_EQ(::write(in[1], first.data(), first.size()), static_cast<ssize_t>(first.size()));
  const std::string got = read_lines(out[0], 2);  // header + the first estimate, while stdin stays open
  EXPECT_EQ(count_lines(got), 2u);
  const std::string second = row2 + "\n";
  ASSERT_EQ(::write(in[1], second.data(), second.size()), static_cast<ssize_t>(second.size()));
  EXPECT_EQ(count_lines(read_lines(out[0], 1)), 1u);
  ::close(in[1]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ::close(out[0]);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
}

// docs/results.md has three writers: `results` replaces its body and keeps the sections that
// task-results and fit-results own, byte for byte, in their order.
TEST(ResultsCommand, KeepsTheTaskAndFittedSections) {
  TempDir d;
  const std::string doc = d.file("results.md");
  const std::string task = "<!-- hapticloc task-results: begin -->\n## Tasks\nkept task\n<!-- hapticloc task-results: end -->\n";
  const std::string fit = "<!-- hapticloc fit-results: begin -->\nkept fit\n<!-- hapticloc fit-results: end -->\n";
  testing::write_text(doc, "# stale body\n\n" + task + "\n" + fit);
  const auto r = run_cli("results --seeds 1 --features bump --models proprio --out '" + doc + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string after = read_text(doc);
  EXPECT_EQ(after.find("stale body"), std::string::npos);
  EXPECT_NE(after.find("## Findings"), std::string::npos);
  const auto t = after.find(task), f = after.find(fit);
  ASSERT_NE(t, std::string::npos) << after;
  ASSERT_NE(f, std::string::npos) << after;
  EXPECT_LT(t, f);
}

}  // namespace
}  // namespace hapticloc
