// `hapticloc bench --matrix` through the built CLI on a tiny matrix: JSON with every row and the
// worst case, a readable summary, no progress output when stderr is not a terminal, and clear errors.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "support/cli_support.hpp"
#include "support/test_support.hpp"

namespace hapticloc {
namespace {
using testing::read_text;
using testing::run_cli;

TEST(BenchMatrixCli, QuickMatrixWritesEveryRowAndTheWorstCase) {
  testing::TempDir dir;
  const auto r = run_cli("bench --matrix --quick --no-python --corpora bump-s1,syn-0.5in --models proprio,tactile "
                         "--particle-counts 10 --steps 3 --build-pairs 300 --json '" + dir.file("m.json") + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find('%'), std::string::npos) << r.err;  // piped: no progress line
  const auto j = nlohmann::json::parse(read_text(dir.file("m.json")));
  ASSERT_EQ(j["rows"].size(), 2u * 2u * 1u * 2u);  // corpora x models x counts x paths
  ASSERT_EQ(j["worst_case"].size(), 4u);
  EXPECT_EQ(j["map_builds"][0]["pairs"], 300);
  EXPECT_NE(r.out.find("worst case over corpora"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("map build, 300 pairs"), std::string::npos) << r.out;
}

TEST(BenchMatrixCli, RejectsMixedModesAndMissingInputs) {
  auto r = run_cli("bench --matrix --map x.hlmap --no-python");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--matrix builds its own corpora"), std::string::npos) << r.err;
  r = run_cli("bench --models proprio");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--map and --log are required"), std::string::npos) << r.err;
  r = run_cli("bench --matrix --no-python --seeds 5-2");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--seeds: '5-2'"), std::string::npos) << r.err;
  r = run_cli("bench --matrix --no-python --corpora nowhere --build-pairs 0");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no corpus named 'nowhere'"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace hapticloc
