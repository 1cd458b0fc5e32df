// Bad input through the CLI: a clear error naming file, line and field, a non-zero exit, no crash.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "support/cli_support.hpp"
#include "support/test_support.hpp"

namespace hapticloc {
namespace {

using testing::run_cli;
using testing::TempDir;
using testing::write_text;
using ::testing::HasSubstr;

const char* kHeader = "scan,swipe,t,hand_x,hand_y,x,y,prop.a,prop.b\n";

std::string good_rows(int n) {
  std::string s;
  for (int i = 0; i < n; ++i) {
    const double x = 0.01 * i, y = 0.1 * (i % 5);
    s += "0," + std::to_string(i / 10) + "," + std::to_string(0.01 * i) + "," + std::to_string(x) + "," +
         std::to_string(y) + "," + std::to_string(x) + "," + std::to_string(y) + "," + std::to_string(x * x) + "," +
         std::to_string(y + x) + "\n";
  }
  return s;
}

struct Case {
  const char* name;
  std::string csv;
  std::string expect_location;  // "FILE:LINE" suffix or field text that must appear
  std::string expect_field;
};

class TrainRejects : public ::testing::TestWithParam<Case> {};

TEST_P(TrainRejects, WithFileLineAndField) {
  TempDir d;
  const std::string f = d.file("corpus.csv");
  write_text(f, GetParam().csv);
  const auto r = run_cli("train --corpus '" + f + "' --out '" + d.file("m.hlmap") + "'");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr(f + GetParam().expect_location));
  if (!GetParam().expect_field.empty()) {
    EXPECT_THAT(r.err, HasSubstr("'" + GetParam().expect_field + "'"));
  }
  EXPECT_FALSE(std::filesystem::exists(d.file("m.hlmap"))) << "no map may be left behind";
}

INSTANTIATE_TEST_SUITE_P(
    BadCorpora, TrainRejects,
    ::testing::Values(
        Case{"missing_column", "scan,swipe,t,hand_x,x,y,prop.a\n0,0,0,0,0,0,1\n", ":1", "hand_y"},
        Case{"non_numeric", std::string(kHeader) + good_rows(3) + "0,0,0.1,0.2,0.3,0.2,0.3,abc,1\n", ":5", "prop.a"},
        Case{"nan", std::string(kHeader) + good_rows(2) + "0,0,0.1,0.2,0.3,0.2,0.3,nan,1\n", ":4", "prop.a"},
        Case{"ragged_row", std::string(kHeader) + good_rows(2) + "0,0,0.1,0.2\n", ":4", ""},
        Case{"empty_file", "", "", ""},
        Case{"header_only", kHeader, "", ""}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(TrainRejectsK, LargerThanTheCorpus) {
  TempDir d;
  write_text(d.file("c.csv"), std::string(kHeader) + good_rows(12));
  const auto r = run_cli("train --corpus '" + d.file("c.csv") + "' --out '" + d.file("m.hlmap") + "' --k 30");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("k = 30"));
  EXPECT_THAT(r.err, HasSubstr("12 rows"));
}

TEST(MapRejects, TruncatedAndForeignFiles) {
  TempDir d;
  write_text(d.file("c.csv"), std::string(kHeader) + good_rows(60));
  ASSERT_EQ(run_cli("train --corpus '" + d.file("c.csv") + "' --out '" + d.file("m.hlmap") + "' --k 5").exit_code, 0);
  const std::string bytes = testing::read_text(d.file("m.hlmap"));
  write_text(d.file("cut.hlmap"), bytes.substr(0, bytes.size() / 2));
  auto r = run_cli("info '" + d.file("cut.hlmap") + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr(d.file("cut.hlmap")));
  write_text(d.file("foreign.hlmap"), "\x89PNG\r\n\x1a\n0000000000000000000000");
  r = run_cli("info '" + d.file("foreign.hlmap") + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("not a hapticloc map"));
}

TEST(ModelRejects, UnknownNameListsTheValidOnes) {
  TempDir d;
  write_text(d.file("c.csv"), std::string(kHeader) + good_rows(60));
  ASSERT_EQ(run_cli("train --corpus '" + d.file("c.csv") + "' --out '" + d.file("m.hlmap") + "' --k 5").exit_code, 0);
  const auto r = run_cli("localize --map '" + d.file("m.hlmap") + "' --log '" + d.file("c.csv") + "' --model nope --k 5");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("nope"));
  EXPECT_THAT(r.err, HasSubstr("proprio"));
}

}  // namespace
}  // namespace hapticloc

namespace hapticloc {
namespace {

// One --seeds grammar (a seed or a range A-B, comma-separated) for every command that runs seeds; a bad
// list exits 2 naming the item before any work starts.
TEST(SeedsRejects, TheSameGrammarInEveryCommand) {
  TempDir d;
  const std::string out = d.file("x.md");
  for (const std::string cmd : {"results", "fit-results"}) {
    auto r = run_cli(cmd + " --seeds 3-1 --out '" + out + "'");
    EXPECT_EQ(r.exit_code, 2) << cmd;
    EXPECT_THAT(r.err, HasSubstr("--seeds: '3-1' is not a seed or a range")) << cmd;
    r = run_cli(cmd + " --seeds 1,x --out '" + out + "'");
    EXPECT_EQ(r.exit_code, 2) << cmd;
    EXPECT_THAT(r.err, HasSubstr("'x'")) << cmd;
    r = run_cli(cmd + " --seeds , --out '" + out + "'");
    EXPECT_EQ(r.exit_code, 2) << cmd;
    EXPECT_THAT(r.err, HasSubstr("names no seed")) << cmd;
  }
  const auto r = run_cli("bench --matrix --no-python --seeds 0-2 --build-pairs 0");
  EXPECT_EQ(r.exit_code, 2);  // bench's seeds are positive
  EXPECT_THAT(r.err, HasSubstr("--seeds")) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace
}  // namespace hapticloc
