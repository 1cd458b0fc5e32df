// `hapticloc query` and `hapticloc analyze` as a process (the library side: tests/eval/test_map_query.cpp).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "support/cli_support.hpp"
#include "support/test_support.hpp"

namespace hapticloc {
namespace {

TEST(QueryCli, StateAndGridThroughTheCli) {
  hapticloc::testing::TempDir dir;
  const std::string d = dir.path().string();
  ASSERT_EQ(hapticloc::testing::run_cli("simulate --feature bump --seed 2 --out " + d).exit_code, 0);
  ASSERT_EQ(hapticloc::testing::run_cli("train --corpus " + d + "/train.csv --out " + d + "/m.hlmap").exit_code, 0);
  auto r = hapticloc::testing::run_cli("query --map " + d + "/m.hlmap --model proprio+tactile --state 1.0,1.0 "
                                       "--measurement-row " + d + "/test.csv:5 --grid 0.25 --out " + d + "/g.csv");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, ::testing::HasSubstr("log-likelihood"));
  EXPECT_THAT(r.out, ::testing::HasSubstr("tact.middle_tip.7"));
  EXPECT_THAT(hapticloc::testing::read_text(d + "/g.csv"), ::testing::StartsWith("x,y,loglik\n"));
  r = hapticloc::testing::run_cli("query --map " + d + "/m.hlmap --model nope --state 1,1 --measurement-row " + d +
                                  "/test.csv:5");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("valid models"));
  r = hapticloc::testing::run_cli("query --map " + d + "/m.hlmap --state 1 --measurement-row " + d + "/test.csv:5");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("X,Y"));
  r = hapticloc::testing::run_cli("query --map " + d + "/m.hlmap --state 1,1 --measurement-row " + d +
                                  "/test.csv:99999999");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("does not exist"));
  r = hapticloc::testing::run_cli("analyze --map " + d + "/m.hlmap --out " + d + "/an");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(hapticloc::testing::read_text(d + "/an/singular_vectors.csv"), ::testing::StartsWith("x,y,v1,v2,v3,v4\n"));
  const std::string analysis = hapticloc::testing::read_text(d + "/an/analysis.json");
  EXPECT_THAT(analysis, ::testing::HasSubstr("rank_energy"));
  EXPECT_THAT(analysis, ::testing::HasSubstr("\"standardized\""));  // the paper's form (Section III-D)
  EXPECT_THAT(r.out, ::testing::HasSubstr("standardized sigma:"));
}

}  // namespace
}  // namespace hapticloc
