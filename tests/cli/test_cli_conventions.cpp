// One behaviour everywhere (issue 11): one exit-code convention, every path option checked the same
// way, messages in the CLI's words, progress on a terminal only, help that lists what applies.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <set>
#include <sstream>
#include <string>

#include "support/cli_support.hpp"
#include "support/test_support.hpp"

namespace hapticloc {
namespace {

namespace fs = std::filesystem;
using testing::CliResult;
using testing::read_text;
using testing::run_cli;
using testing::TempDir;
using testing::write_text;
using ::testing::HasSubstr;
using ::testing::Not;

std::string q(const std::string& p) { return "'" + p + "'"; }

const std::string kHeader = "scan,swipe,t,hand_x,hand_y,x,y,prop.a,prop.b,tact.s.0,tact.s.1\n";

std::string rows(int n, int per_swipe = 20) {
  std::string s;
  char buf[256];
  for (int i = 0; i < n; ++i) {
    const double x = (i % per_swipe) / double(per_swipe - 1), y = (i / per_swipe % 10) / 9.0;
    std::snprintf(buf, sizeof buf, "0,%d,%.3f,%.6g,%.6g,%.6g,%.6g,%.5f,%.5f,%.5f,%.5f\n", i / per_swipe, 0.01 * i, x, y, x, y,
                  x + 0.3 * y, y - 0.2 * x, x * x, y * y);
    s += buf;
  }
  return s;
}

class Conventions : public ::testing::Test {
 protected:
  void SetUp() override {
    corpus_ = d_.file("train.csv");
    map_ = d_.file("m.hlmap");
    log_ = d_.file("log.csv");
    write_text(corpus_, kHeader + rows(200));
    write_text(corpus_ + ".json", R"({"feature_center": [0.5, 0.5], "feature_radius": 0.2})");
    ASSERT_EQ(run_cli("train --corpus " + q(corpus_) + " --out " + q(map_) + " --k 10").exit_code, 0);
    write_text(log_, kHeader + rows(40));
  }
  TempDir d_;
  std::string corpus_, map_, log_;
};

TEST_F(Conventions, OptionErrorsExitTwoWithOneShortMessage) {
  const std::string base = "localize --map " + q(map_) + " --log " + q(log_) + " --out " + q(d_.file("o.csv"));
  for (const std::string& bad : {std::string("localize"), base + " --particles abc", base + " --particles 0", base + " --nonsense",
                                 base + " --inject-fraction 2", "evaluate --map " + q(map_)}) {
    const CliResult r = run_cli(bad);
    EXPECT_EQ(r.exit_code, 2) << bad << "\n" << r.err;  // not the option parser's 105/106/109/114
    EXPECT_EQ(r.err.rfind("hapticloc: error: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_LT(r.err.size(), 300u) << "no 300-digit range: " << r.err;
  }
  EXPECT_EQ(run_cli("localize --help").exit_code, 0);
  EXPECT_EQ(run_cli("--version").exit_code, 0);
}

TEST_F(Conventions, FilesystemErrorsOfOutputsExitThreeWithoutLibraryText) {
  write_text(d_.file("afile"), "x");
  for (const std::string& cmd :
       {"evaluate --map " + q(map_) + " --log " + q(log_) + " --models proprio --quiet --out " + q(d_.file("afile/sub")),
        "analyze --map " + q(map_) + " --sensor s --out " + q(d_.file("afile/sub")),
        "simulate --train-scans 1 --out " + q(d_.file("afile/sub"))}) {
    const CliResult r = run_cli(cmd);
    EXPECT_EQ(r.exit_code, 3) << cmd << "\n" << r.err;
    EXPECT_THAT(r.err, HasSubstr("hapticloc: error: " + d_.file("afile/sub") + ": cannot create the output directory"));
    EXPECT_THAT(r.err, Not(HasSubstr("filesystem error")));
  }
}

TEST_F(Conventions, ADirectoryGivenAsAFileIsNamedByEveryCommand) {
  const std::string dir = d_.file("adir");
  fs::create_directory(dir);
  const std::string o = q(d_.file("o.csv"));
  for (const std::string& cmd : {"localize --map " + q(map_) + " --log " + q(dir) + " --out " + o,
                                 "localize --map " + q(dir) + " --log " + q(log_) + " --out " + o,
                                 "evaluate --map " + q(map_) + " --log " + q(dir) + " --out " + q(d_.file("e")),
                                 "train --corpus " + q(dir) + " --out " + q(d_.file("x.hlmap")),
                                 "info " + q(dir),
                                 "query --map " + q(map_) + " --measurement-row " + q(dir + ":0") + " --state 0,0",
                                 "bench --map " + q(map_) + " --log " + q(dir),
                                 "analyze --map " + q(dir) + " --out " + q(d_.file("a")),
                                 "simulate --config " + q(dir) + " --out " + q(d_.file("s"))}) {
    const CliResult r = run_cli(cmd);
    EXPECT_EQ(r.exit_code, 2) << cmd << "\n" << r.err;
    EXPECT_THAT(r.err, HasSubstr("hapticloc: error: " + dir + ": is a directory")) << cmd;
  }
  // A directory given as an output file.
  const CliResult r = run_cli("localize --map " + q(map_) + " --log " + q(log_) + " --out " + q(dir));
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_THAT(r.err, HasSubstr(dir + ": is a directory, expected a file name"));
}

TEST_F(Conventions, MessagesUseTheCliWords) {
  write_text(d_.file("nostate.csv"), "scan,swipe,t,hand_x,hand_y,prop.a,prop.b,tact.s.0,tact.s.1\n0,0,0,0,0,1,1,1,1\n");
  auto r = run_cli("evaluate --map " + q(map_) + " --log " + q(d_.file("nostate.csv")) + " --out " + q(d_.file("e")));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("an evaluation log (the ground truth) needs the state columns 'x' and 'y'"));
  EXPECT_THAT(r.err, Not(HasSubstr("training corpus")));
  r = run_cli("localize --map " + q(map_) + " --log " + q(log_) + " --out " + q(d_.file("o.csv")) +
              " --model proprio+tactile-gmm-onoff");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("add 'on_feature' (discs and/or boxes) to the training corpus sidecar JSON"));
  EXPECT_THAT(r.err, Not(HasSubstr("ModelConfig")));
}

TEST_F(Conventions, ProgressOnATerminalOnlyForEvaluateTrainAndLocalize) {
  const std::string eval = "evaluate --map " + q(map_) + " --log " + q(log_) + " --out " + q(d_.file("e")) + " --quiet";
  const std::string loc = "localize --map " + q(map_) + " --log " + q(log_) + " --out " + q(d_.file("o.csv"));
  const std::string train = "train --corpus " + q(corpus_) + " --out " + q(d_.file("t.hlmap")) + " --k 10";
  for (const std::string& cmd : {eval, loc, train}) {
    const CliResult piped = run_cli(cmd);
    ASSERT_EQ(piped.exit_code, 0) << piped.err;
    EXPECT_EQ(piped.err.find('\r'), std::string::npos) << "progress on a pipe: " << cmd;
  }
  // HAPTICLOC_PROGRESS=always stands in for a terminal.
  for (const std::string& cmd : {eval, loc, train}) {
    const std::string label = cmd.substr(0, cmd.find(' '));
    const int status = std::system(("HAPTICLOC_PROGRESS=always '" HAPTICLOC_CLI "' " + cmd + " 2>" + q(d_.file("err")) +
                                    " >/dev/null").c_str());
    EXPECT_EQ(status, 0) << cmd;
    const std::string err = read_text(d_.file("err"));
    EXPECT_THAT(err, HasSubstr("\r" + label)) << cmd << ": " << err;
    EXPECT_THAT(err, HasSubstr("100%")) << cmd << ": " << err;
  }
}

TEST_F(Conventions, EvaluateTablePrintsEveryBinThatHasData) {
  // Sparse data: swipes far apart along x, so many bins are empty and the populated ones are not every other.
  std::string sparse;
  char buf[256];
  const double xs[] = {0.0, 0.05, 0.1, 0.65, 0.9, 0.95};
  for (int s = 0; s < 3; ++s)
    for (int i = 0; i < 6; ++i) {
      const double x = xs[i], y = 0.1 * s;
      std::snprintf(buf, sizeof buf, "0,%d,%.3f,%.6g,%.6g,%.6g,%.6g,%.5f,%.5f,%.5f,%.5f\n", s, 0.01 * i, x, y, x, y, x + 0.3 * y,
                    y - 0.2 * x, x * x, y * y);
      sparse += buf;
    }
  write_text(log_, kHeader + sparse);
  const CliResult r = run_cli("evaluate --map " + q(map_) + " --log " + q(log_) + " --out " + q(d_.file("e")));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::set<std::string> bins;
  std::istringstream curve(read_text(d_.file("e/curve.csv")));
  std::string line;
  std::getline(curve, line);
  while (std::getline(curve, line)) bins.insert(line.substr(line.find(',') + 1, line.find(',', line.find(',') + 1) - line.find(',') - 1));
  ASSERT_EQ(bins.size(), 6u);
  std::size_t table_rows = 0;
  std::istringstream table(r.out);
  while (std::getline(table, line)) {
    const auto first = line.find_first_not_of(' ');
    table_rows += first != std::string::npos && (line[first] == '+' || line[first] == '-') && line.find('|') != std::string::npos;
  }
  EXPECT_EQ(table_rows, bins.size()) << r.out;
}

TEST_F(Conventions, HelpListsOnlyTheOptionsThatApply) {
  const CliResult query = run_cli("query --help");
  EXPECT_THAT(query.out, Not(HasSubstr("--particles")));
  EXPECT_THAT(query.out, Not(HasSubstr("--keep-belief")));
  EXPECT_THAT(query.out, HasSubstr("--k"));
  const CliResult bench = run_cli("bench --help");
  EXPECT_THAT(bench.out, Not(HasSubstr("--particles ")));
  EXPECT_THAT(bench.out, HasSubstr("--particle-counts"));
  const CliResult localize = run_cli("localize --help");
  EXPECT_THAT(localize.out, HasSubstr("proprio+tactile-gmm-onoff"));
  EXPECT_THAT(localize.out, Not(HasSubstr("see 'hapticloc evaluate --help'")));
  EXPECT_THAT(run_cli("--help").out, HasSubstr("Exit status: 0 done, 1 internal error, 2 wrong option or input, 3 output not written"));
}

}  // namespace
}  // namespace hapticloc
