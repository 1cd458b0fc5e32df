// Settings at a non-default value, end to end: a CLI flag reaches the model the command builds.
// `query --k 5` prints the log-likelihood of the model make_model builds with ModelConfig::k = 5 (and
// not that of k = 30).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "hapticloc/eval/map_query.hpp"
#include "hapticloc/io/corpus.hpp"
#include "hapticloc/map/map_file.hpp"
#include "hapticloc/models/model_registry.hpp"
#include "support/cli_support.hpp"
#include "support/test_support.hpp"

namespace hapticloc {
namespace {

double printed_log_likelihood(const std::string& out) {
  const std::string key = "log-likelihood ";
  const auto pos = out.find(key);
  if (pos == std::string::npos) return std::nan("");
  return std::stod(out.substr(pos + key.size()));
}

TEST(CliSettings, KFlagReachesTheModel) {
  testing::TempDir dir;
  const std::string d = dir.path().string();
  ASSERT_EQ(testing::run_cli("simulate --feature bump --seed 2 --train-scans 1 --out " + d).exit_code, 0);
  ASSERT_EQ(testing::run_cli("train --corpus " + d + "/train.csv --out " + d + "/m.hlmap").exit_code, 0);
  const std::string query = "query --map " + d + "/m.hlmap --model proprio --state 1.1,1.05 --measurement-row " + d +
                            "/test.csv:40";
  const auto r5 = testing::run_cli(query + " --k 5");
  const auto r30 = testing::run_cli(query + " --k 30");
  ASSERT_EQ(r5.exit_code, 0) << r5.err;
  ASSERT_EQ(r30.exit_code, 0) << r30.err;
  const double cli5 = printed_log_likelihood(r5.out), cli30 = printed_log_likelihood(r30.out);
  ASSERT_TRUE(std::isfinite(cli5) && std::isfinite(cli30)) << r5.out;

  const auto map = load_map(d + "/m.hlmap");
  CorpusReadOptions ro;
  ro.expected = map->channels();
  const Measurement z = measurement_row(read_corpus(d + "/test.csv", ro), 40);
  StateMatrix x(1, 2);
  x << 1.1, 1.05;
  Eigen::VectorXd ll(1);
  ModelConfig k5;
  k5.k = 5;
  make_model("proprio", map, k5)->log_likelihood(x, z, ll);
  EXPECT_NEAR(cli5, ll[0], 1e-5 * std::max(1.0, std::abs(ll[0])));  // printed with 6 significant digits
  make_model("proprio", map, ModelConfig{})->log_likelihood(x, z, ll);
  EXPECT_NEAR(cli30, ll[0], 1e-5 * std::max(1.0, std::abs(ll[0])));
  EXPECT_GT(std::abs(cli5 - cli30), 1e-3) << "--k 5 and --k 30 gave the same model";
}

}  // namespace
}  // namespace hapticloc
