// The bad-input suite (issue 4): one test per class of bad input, each through the CLI, asserting the
// exact message (file, line, field, what was expected), a non-zero exit and no output left behind.
// docs/errors.md lists the same classes and messages.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

#include "support/cli_support.hpp"
#include "support/test_support.hpp"

namespace hapticloc {
namespace {

namespace fs = std::filesystem;
using testing::read_text;
using testing::run_cli;
using testing::TempDir;
using testing::write_text;
using ::testing::HasSubstr;

const std::string kHeader = "scan,swipe,t,hand_x,hand_y,x,y,prop.a,prop.b\n";

// n rows over a small 2-D patch: states vary, channels are smooth functions of them.
std::string rows(int n) {
  std::string s;
  char buf[160];
  for (int i = 0; i < n; ++i) {
    const double x = 0.01 * i, y = 0.1 * (i % 5);
    std::snprintf(buf, sizeof buf, "0,%d,%.2f,%.2f,%.1f,%.2f,%.1f,%.4f,%.3f\n", i / 10, 0.01 * i, x, y, x, y, x * x, y + x);
    s += buf;
  }
  return s;
}

std::string q(const std::string& path) { return "'" + path + "'"; }

// train must fail with exactly `message` (after "hapticloc: error: FILE") and leave no map.
void expect_train_rejects(const std::string& csv, const std::string& message, const std::string& extra_args = "") {
  TempDir d;
  const std::string f = d.file("corpus.csv");
  write_text(f, csv);
  const auto r = run_cli("train --corpus " + q(f) + " --out " + q(d.file("m.hlmap")) + " " + extra_args);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.err, "hapticloc: error: " + f + message + "\n");
  EXPECT_FALSE(fs::exists(d.file("m.hlmap"))) << "no map may be left behind";
  for (const auto& e : fs::directory_iterator(d.path()))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << "temporary left: " << e.path();
}

TEST(BadInput, MissingColumn) {
  expect_train_rejects("scan,swipe,t,hand_x,x,y,prop.a\n0,0,0,0,0,0,1\n", ":1: field 'hand_y': missing required column");
}

TEST(BadInput, MissingStateColumnInATrainingCorpus) {
  expect_train_rejects("scan,swipe,t,hand_x,hand_y,prop.a\n0,0,0,0,0,1\n", ":1: field 'x': missing required column (all missing: 'x' 'y'); a training corpus needs the state "
                       "columns 'x' and 'y'");
}

TEST(BadInput, DuplicatedColumn) {
  expect_train_rejects("scan,swipe,t,hand_x,hand_y,x,y,prop.a,prop.b,prop.a\n0,0,0,0,0,0,0,1,2,3\n",
                       ":1: field 'prop.a': duplicated column (columns 8 and 10)");
}

TEST(BadInput, NonNumericField) {
  expect_train_rejects(kHeader + rows(3) + "0,0,0.1,0.2,0.3,0.2,0.3,abc,1\n",
                       ":5: field 'prop.a': expected a number, got 'abc'");
}

TEST(BadInput, NaNField) {
  expect_train_rejects(kHeader + rows(3) + "0,0,0.1,0.2,0.3,0.2,0.3,nan,1\n",
                       ":5: field 'prop.a': expected a finite number, got 'nan'");
}

TEST(BadInput, InfinityInALength) {
  expect_train_rejects(kHeader + rows(3) + "0,0,0.1,inf,0.3,0.2,0.3,1,1\n",
                       ":5: field 'hand_x': expected a finite number, got 'inf'");
}

TEST(BadInput, NegativeInfinityInAChannel) {
  expect_train_rejects(kHeader + rows(3) + "0,0,0.1,0.2,0.3,0.2,0.3,-inf,1\n",
                       ":5: field 'prop.a': expected a finite number, got '-inf'");
}

TEST(BadInput, RaggedRowTooShort) {
  expect_train_rejects(kHeader + rows(3) + "0,0,0.1,0.2\n" + rows(2),
                       ":5: wrong number of fields: expected 9 fields, got 4");
}

TEST(BadInput, RaggedRowTooLong) {
  expect_train_rejects(kHeader + rows(3) + "0,0,0.1,0.2,0.3,0.2,0.3,1,1,5\n",
                       ":5: wrong number of fields: expected 9 fields, got 10");
}

TEST(BadInput, EmptyFile) { expect_train_rejects("", ":1: empty file: expected a header row"); }

TEST(BadInput, HeaderOnly) { expect_train_rejects(kHeader, ":1: the file has a header but no data rows"); }

TEST(BadInput, HugeLine) {
  expect_train_rejects(kHeader + rows(3) + "0,0,0.1,0.2,0.3,0.2,0.3,1," + std::string(2u << 20, '1') + "\n",
                       ":5: line longer than 1 MiB (1048576 bytes); is this a CSV file?");
}

TEST(BadInput, NonIntegralSwipe) {
  expect_train_rejects(kHeader + "0,1.5,0,0,0,0,0,1,1\n", ":2: field 'swipe': expected an integer, got '1.5'");
}

TEST(BadInput, WrongLengthUnitInTheSidecar) {
  TempDir d;
  const std::string f = d.file("c.csv");
  write_text(f, kHeader + rows(30));
  write_text(f + ".json", "{\"unit\": \"ft\"}");
  const auto r = run_cli("train --corpus " + q(f) + " --out " + q(d.file("m.hlmap")));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "hapticloc: error: " + f + ".json: field 'unit': unknown length unit 'ft' (valid units: inch, in, mm, cm, m)\n");
  EXPECT_FALSE(fs::exists(d.file("m.hlmap")));
}

TEST(BadInput, MalformedSidecar) {
  TempDir d;
  const std::string f = d.file("c.csv");
  write_text(f, kHeader + rows(30));
  write_text(f + ".json", "{\"on_feature\": {\"discs\": [{\"center\": [0, 0], \"radius\": -1}]}}");
  const auto r = run_cli("train --corpus " + q(f) + " --out " + q(d.file("m.hlmap")));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr(f + ".json: field 'on_feature.discs[0].radius'"));
  EXPECT_FALSE(fs::exists(d.file("m.hlmap")));
}

// Regression (fuzz_sidecar crash): a number that overflows a double is not a JSON syntax error, and
// escaped the reader as nlohmann's out_of_range.
TEST(BadInput, SidecarNumberOutOfRange) {
  TempDir d;
  const std::string f = d.file("c.csv");
  write_text(f, kHeader + rows(30));
  write_text(f + ".json", "{\"unit\": 666666667e666666666}");
  const auto r = run_cli("train --corpus " + q(f) + " --out " + q(d.file("m.hlmap")));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr(f + ".json: malformed JSON: number overflow"));
  EXPECT_FALSE(fs::exists(d.file("m.hlmap")));
}

TEST(BadInput, KLargerThanTheCorpus) {
  TempDir d;
  const std::string f = d.file("c.csv");
  write_text(f, kHeader + rows(30));
  const auto r = run_cli("train --corpus " + q(f) + " --out " + q(d.file("m.hlmap")) + " --k 31");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "hapticloc: error: k = 31 is larger than the corpus " + f + " (30 rows)\n");
  EXPECT_FALSE(fs::exists(d.file("m.hlmap")));
}

TEST(BadInput, AllTrainingStatesIdentical) {
  std::string csv = kHeader;
  for (int i = 0; i < 30; ++i) csv += "0,0," + std::to_string(0.01 * i) + ",0,0,1,2," + std::to_string(i) + ",1\n";
  expect_train_rejects(csv, ": field 'x': all training states are identical: the map cannot tell states apart");
}

// A trained map (2 channels, prop only) in a temp dir, for the tests that need one.
class WithMap : public ::testing::Test {
 protected:
  void SetUp() override {
    corpus_ = d_.file("train.csv");
    map_ = d_.file("m.hlmap");
    write_text(corpus_, kHeader + rows(60));
    // evaluate needs the feature's centre and radius before it builds a model
    write_text(corpus_ + ".json", "{\"feature_center\": [0.3, 0.2], \"feature_radius\": 0.1}");
    ASSERT_EQ(run_cli("train --corpus " + q(corpus_) + " --out " + q(map_) + " --k 5").exit_code, 0);
  }
  // Every command that reads `log` against the map must fail with `message` and write nothing.
  void expect_log_rejected(const std::string& log, const std::string& message, const std::string& model = "proprio") {
    const std::string out = d_.file("out.csv"), dir = d_.file("evaldir");
    auto r = run_cli("localize --map " + q(map_) + " --log " + q(log) + " --out " + q(out) + " --model " + model);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(r.err, "hapticloc: error: " + message + "\n");
    EXPECT_FALSE(fs::exists(out)) << "localize left an output file behind on a bad input";
    r = run_cli("evaluate --map " + q(map_) + " --log " + q(log) + " --out " + q(dir) + " --models " + model);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(r.err, "hapticloc: error: " + message + "\n");
    EXPECT_FALSE(fs::exists(dir)) << "evaluate left an output directory behind on a bad input";
  }
  TempDir d_;
  std::string corpus_, map_;
};

TEST_F(WithMap, LogLackingAChannelOfTheMap) {
  const std::string log = d_.file("log.csv");
  write_text(log, "scan,swipe,t,hand_x,hand_y,x,y,prop.a\n0,0,0,0,0,0,0,1\n");
  expect_log_rejected(log, log + ":1: field 'prop.b': channel needed by the expected layout is missing (1 of 2 missing: prop.b)");
}

TEST_F(WithMap, ModelNeedingTactileChannelsOnAPropOnlyMap) {
  expect_log_rejected(corpus_,
                      "model 'proprio+tactile' needs channels matching 'tact.*' but the map has none (no channel matches "
                      "'tact.*'); the map's channels are: prop.a, prop.b",
                      "proprio+tactile");
}

TEST_F(WithMap, UnknownModelName) {
  expect_log_rejected(corpus_,
                      "unknown model 'nope'; valid models: proprio, proprio+tactile, proprio+tactile-gmm, "
                      "proprio+tactile-gmm-onoff, tactile, tactile-gmm",
                      "nope");
}

TEST_F(WithMap, BadFirstRowOfALogLeavesNoOutput) {
  const std::string log = d_.file("log.csv");
  write_text(log, kHeader + "0,0,0.1,0.2,0.3,0.2,0.3,abc,1\n");
  expect_log_rejected(log, log + ":2: field 'prop.a': expected a number, got 'abc'");
}

TEST_F(WithMap, EmptyLog) {
  const std::string log = d_.file("log.csv");
  write_text(log, "");
  expect_log_rejected(log, log + ":1: empty file: expected a header row");
}

TEST_F(WithMap, BadRowMidLogLeavesNothingUnderTheOutputName) {
  const std::string log = d_.file("log.csv"), out = d_.file("out.csv");
  write_text(log, kHeader + rows(3) + "0,0,0.1,0.2,0.3,0.2,0.3,abc,1\n" + rows(3));
  auto r = run_cli("localize --map " + q(map_) + " --log " + q(log) + " --out " + q(out));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "hapticloc: error: " + log + ":5: field 'prop.a': expected a number, got 'abc'\n");
  // A failed command leaves no partial output under a final name (issue 11)...
  EXPECT_FALSE(fs::exists(out));
  // ...while a stream's consumer already has the complete rows before the error.
  r = run_cli("localize --map " + q(map_) + " --log " + q(log) + " --out -");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 4);  // header + 3 rows
}

class MapFileRejects : public WithMap {
 protected:
  std::string bytes() const { return read_text(map_); }
  void expect_info_rejects(const std::string& content, const std::string& reason) {
    const std::string f = d_.file("bad.hlmap");
    write_text(f, content);
    auto r = run_cli("info " + q(f));
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(r.err, "hapticloc: error: " + f + ": " + reason + "\n");
    r = run_cli("localize --map " + q(f) + " --log " + q(corpus_) + " --out " + q(d_.file("o.csv")));
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_THAT(r.err, HasSubstr(f + ": " + reason));
    EXPECT_FALSE(fs::exists(d_.file("o.csv")));
  }
};

TEST_F(MapFileRejects, Truncated) {
  const std::string b = bytes();
  expect_info_rejects(b.substr(0, b.size() - 100),
                      "truncated: expected 20 + " + std::to_string(b.size() - 28) + " + 8 bytes (header, payload, checksum), got " +
                          std::to_string(b.size() - 100));
}

TEST_F(MapFileRejects, ShorterThanAHeader) {
  expect_info_rejects(bytes().substr(0, 12), "truncated: expected at least 28 bytes, got 12");
}

TEST_F(MapFileRejects, BitFlipped) {
  std::string b = bytes();
  b[b.size() / 2] = static_cast<char>(b[b.size() / 2] ^ 0x10);
  expect_info_rejects(b, "corrupt (checksum mismatch)");
}

TEST_F(MapFileRejects, FromAFutureFormatVersion) {
  std::string b = bytes();
  b[8] = 7;  // u32 little-endian version
  expect_info_rejects(b, "written by a newer hapticloc, format version 7; this build reads <=3");
}

TEST_F(MapFileRejects, FromAnotherProgram) {
  expect_info_rejects(std::string("\x89PNG\r\n\x1a\n", 8) + std::string(100, '\0'),
                      "not a hapticloc map file (wrong magic bytes)");
}

TEST_F(MapFileRejects, ACsvCorpusGivenAsTheMap) {
  expect_info_rejects(kHeader + rows(3), "not a hapticloc map file (wrong magic bytes; it looks like a text file, e.g. a CSV corpus)");
}

TEST_F(MapFileRejects, Empty) { expect_info_rejects("", "empty file, not a hapticloc map file"); }

TEST(BadInput, UnknownFeatureName) {
  TempDir d;
  const auto r = run_cli("simulate --feature blob --out " + q(d.file("sim")));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "hapticloc: error: unknown feature 'blob' (valid: bump, snap, grommet)\n");
  EXPECT_FALSE(fs::exists(d.file("sim")));
}

}  // namespace
}  // namespace hapticloc
