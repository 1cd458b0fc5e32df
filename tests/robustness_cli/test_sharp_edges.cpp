// Issue 11, through the CLI: no input crashes or exhausts hapticloc, no command loses or overwrites
// data, every near-miss is named. One test per item of the issue (docs/errors.md lists them).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <set>
#include <sstream>
#include <string>
#include <thread>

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

// n rows on a 1 x 1 in patch (20 per swipe, each swipe a row of the patch), `scale` lengths per inch.
std::string rows(int n, double scale = 1.0, int per_swipe = 20) {
  std::string s;
  char buf[256];
  for (int i = 0; i < n; ++i) {
    const double x = (i % per_swipe) / double(per_swipe - 1), y = (i / per_swipe % 10) / 9.0;
    std::snprintf(buf, sizeof buf, "0,%d,%.3f,%.6g,%.6g,%.6g,%.6g,%.5f,%.5f,%.5f,%.5f\n", i / per_swipe, 0.01 * i,
                  scale * x, scale * y, scale * x, scale * y, x + 0.3 * y, y - 0.2 * x, std::sin(3 * x), std::cos(2 * y));
    s += buf;
  }
  return s;
}

std::size_t lines_of(const std::string& text) { return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')); }

bool has_temporaries(const fs::path& dir) {
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().filename().string().find(".tmp.") != std::string::npos) return true;
  return false;
}

// Runs a shell command line (for ulimit, pipes and concurrent runs); returns the exit status.
int shell(const std::string& line) {
  const int status = std::system(line.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

class SharpEdges : public ::testing::Test {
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
  CliResult localize(const std::string& extra, const std::string& out = "") {
    return run_cli("localize --map " + q(map_) + " --log " + q(log_) + " --out " + q(out.empty() ? d_.file("o.csv") : out) +
                   " " + extra);
  }
  TempDir d_;
  std::string corpus_, map_, log_;
};

// ---- Crashes and data loss

TEST_F(SharpEdges, AnalyzeOnAGridOfFewerCellsThanVectorsWritesOnlyRealVectors) {
  const auto r = run_cli("analyze --map " + q(map_) + " --out " + q(d_.file("a")) + " --sensor s --grid 1.5");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string csv = read_text(d_.file("a/singular_vectors.csv"));
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "x,y,v1");  // 1 cell: one vector, not four of garbage
  EXPECT_EQ(lines_of(csv), 2u);
}

TEST_F(SharpEdges, DeeplyNestedSidecarIsAnErrorNotAStackOverflow) {
  write_text(log_ + ".json", "{\"x\": " + std::string(100000, '[') + std::string(100000, ']') + "}");
  auto r = localize("");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.err, "hapticloc: error: " + log_ + ".json: JSON nested deeper than 64 levels\n");
  write_text(corpus_ + ".json", "{\"x\": " + std::string(100000, '[') + std::string(100000, ']') + "}");
  r = run_cli("train --corpus " + q(corpus_) + " --out " + q(d_.file("m2.hlmap")));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("nested deeper than 64 levels"));
}

TEST_F(SharpEdges, WriteErrorsAreErrorsAndLeaveNoPartialOutput) {
  // A link to /dev/full: the device is written in place (ENOSPC); a regression would only replace the link.
  const std::string full = d_.file("full");
  fs::create_symlink("/dev/full", full);
  auto r = localize("", full);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_THAT(r.err, HasSubstr(full + ": write failed: No space left on device"));
  r = run_cli("bench --map " + q(map_) + " --log " + q(log_) + " --models proprio --particle-counts 10 --steps 3 --no-baseline --json " + q(full));
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_THAT(r.err, HasSubstr("write failed"));
  EXPECT_EQ(shell("'" HAPTICLOC_CLI "' info " + q(map_) + " >/dev/full 2>/dev/null"), 3);
  EXPECT_TRUE(fs::is_symlink(full));

  // A full disk (here a file size limit of 512 bytes): evaluate leaves neither curve.csv nor summary.json.
  const std::string out = d_.file("eval");
  const int code = shell("ulimit -f 1; trap '' XFSZ; '" HAPTICLOC_CLI "' evaluate --map " + q(map_) + " --log " + q(log_) +
                         " --out " + q(out) + " --models proprio,tactile --quiet 2>" + q(d_.file("err")));
  EXPECT_EQ(code, 3) << read_text(d_.file("err"));
  EXPECT_THAT(read_text(d_.file("err")), HasSubstr("write failed"));
  EXPECT_FALSE(fs::exists(out + "/curve.csv"));
  EXPECT_FALSE(fs::exists(out + "/summary.json"));
  EXPECT_FALSE(has_temporaries(d_.path()));
}

TEST_F(SharpEdges, AnOutputNamingAnInputIsRefusedBeforeAnythingIsWritten) {
  const std::string log_before = read_text(log_), map_before = read_text(map_), corpus_before = read_text(corpus_);
  auto r = localize("", log_);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "hapticloc: error: --out '" + log_ + "' is the same file as the input --log '" + log_ +
                       "'; refusing to overwrite an input (choose another output path)\n");
  r = localize("", d_.file("sub/../m.hlmap"));  // another spelling
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("the same file as the input --map"));
  fs::create_symlink(corpus_, d_.file("link.csv"));
  r = run_cli("train --corpus " + q(corpus_) + " --out " + q(d_.file("link.csv")));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("the same file as the input --corpus"));
  r = run_cli("train --corpus " + q(corpus_) + " --out " + q(corpus_ + ".json"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("the same file as the input the corpus's sidecar"));
  EXPECT_EQ(read_text(log_), log_before);
  EXPECT_EQ(read_text(map_), map_before);
  EXPECT_EQ(read_text(corpus_), corpus_before);
}

TEST_F(SharpEdges, RenameNeverReplacesALinkOrAFifo) {
  write_text(d_.file("real.hlmap"), "old");
  fs::create_symlink(d_.file("real.hlmap"), d_.file("link.hlmap"));
  auto r = run_cli("train --corpus " + q(corpus_) + " --out " + q(d_.file("link.hlmap")) + " --k 10");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::is_symlink(d_.file("link.hlmap")));
  EXPECT_EQ(read_text(d_.file("real.hlmap")), read_text(map_));
  // A FIFO is written into, and stays a FIFO.
  const std::string fifo = d_.file("fifo");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const int code = shell("cat " + q(fifo) + " > " + q(d_.file("from_fifo")) + " & '" HAPTICLOC_CLI "' localize --map " +
                         q(map_) + " --log " + q(log_) + " --out " + q(fifo) + " 2>/dev/null; s=$?; wait; exit $s");
  EXPECT_EQ(code, 0);
  EXPECT_TRUE(fs::is_fifo(fifo));
  EXPECT_EQ(lines_of(read_text(d_.file("from_fifo"))), 41u);
}

TEST_F(SharpEdges, ConcurrentLocalizeRunsOnOneOutputNeverInterleave) {
  write_text(log_, kHeader + rows(3000));
  const std::string out = d_.file("same.csv"), cmd = "'" HAPTICLOC_CLI "' localize --map " + q(map_) + " --log " + q(log_) +
                                                    " --out " + q(out) + " 2>/dev/null";
  for (int trial = 0; trial < 3; ++trial) {
    ASSERT_EQ(shell(cmd + " & " + cmd + " & " + cmd + "; s=$?; wait; exit $s"), 0);
    std::istringstream text(read_text(out));
    std::size_t n = 0;
    for (std::string l; std::getline(text, l); ++n)
      ASSERT_EQ(std::count(l.begin(), l.end(), ','), 14) << "trial " << trial << " line " << n + 1 << ": " << l;
    EXPECT_EQ(n, 3001u);
  }
  EXPECT_FALSE(has_temporaries(d_.path()));
}

TEST_F(SharpEdges, ErrorsAfterStartLeaveNoHeaderOnlyFileAndKeepAnExistingOutput) {
  const std::string out = d_.file("o.csv");
  for (const char* bad : {"--process-var nan", "--inject-fraction nan", "--particles 1000000000"}) {
    const auto r = localize(bad);
    EXPECT_EQ(r.exit_code, 2) << bad;
    EXPECT_FALSE(fs::exists(out)) << bad;
  }
  write_text(out, "previous results\n");
  write_text(d_.file("bad.csv"), kHeader + "0,0,0,0,0,0,0,abc,1,1,1\n");
  auto r = run_cli("localize --map " + q(map_) + " --log " + q(d_.file("bad.csv")) + " --out " + q(out));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(read_text(out), "previous results\n");  // a file the command did not create is never deleted
  // A bad row mid-log: the final name gets nothing (streaming consumers use --out -).
  write_text(d_.file("mid.csv"), kHeader + rows(5) + "0,0,0,0,0,0,0,abc,1,1,1\n");
  r = run_cli("localize --map " + q(map_) + " --log " + q(d_.file("mid.csv")) + " --out " + q(out));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(read_text(out), "previous results\n");
  EXPECT_FALSE(has_temporaries(d_.path()));
}

TEST_F(SharpEdges, InterruptedRunRemovesItsTemporaryAndDiesOfTheSignal) {
  const std::string out = d_.file("o.csv");
  int in_pipe[2];
  ASSERT_EQ(::pipe(in_pipe), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::dup2(in_pipe[0], 0);
    ::close(in_pipe[0]);
    ::close(in_pipe[1]);
    const int devnull = ::open("/dev/null", O_WRONLY);
    ::dup2(devnull, 2);
    ::execl(HAPTICLOC_CLI, HAPTICLOC_CLI, "localize", "--map", map_.c_str(), "--log", "-", "--out", out.c_str(),
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::close(in_pipe[0]);
  const std::string head = kHeader + rows(5);
  ASSERT_EQ(::write(in_pipe[1], head.data(), head.size()), static_cast<ssize_t>(head.size()));
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!has_temporaries(d_.path()) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_TRUE(has_temporaries(d_.path()));
  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ::close(in_pipe[1]);
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_EQ(WTERMSIG(status), SIGTERM);  // a shell reports 143
  EXPECT_FALSE(has_temporaries(d_.path()));
  EXPECT_FALSE(fs::exists(out));
}

// ---- Bounded time and memory

TEST_F(SharpEdges, SizesBeyondTheLimitsAreRefusedNamingTheLimit) {
  auto r = localize("--k 5000");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--k: '5000' is out of range: the limit is [1, 1000]"));
  r = localize("--k 500");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--k 500 is larger than the map (200 training pairs)"));
  r = localize("--particles 20000000");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("the limit is [1, 10000000]"));
  const std::string bench = "bench --map " + q(map_) + " --log " + q(log_) + " --models proprio --steps 3 ";
  for (const char* counts : {"1000000000", "-5", "1e3"}) {
    r = run_cli(bench + "--particle-counts " + counts);
    EXPECT_EQ(r.exit_code, 2) << counts;
    EXPECT_THAT(r.err, HasSubstr("--particle-counts")) << counts;
  }
  r = run_cli(bench + "--max-seconds nan");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--max-seconds"));
  write_text(d_.file("sim.json"), R"({"material": {"variation_waves": 1000000000}})");
  r = run_cli("simulate --config " + q(d_.file("sim.json")) + " --out " + q(d_.file("sim")));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("material.variation_waves must be <= 1000"));
  write_text(d_.file("sim.json"), R"({"protocol": {"samples_per_swipe": 100000, "swipes_per_scan": 1000}})");
  r = run_cli("simulate --config " + q(d_.file("sim.json")) + " --out " + q(d_.file("sim")));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("more than the limit of 10,000,000"));
  EXPECT_FALSE(fs::exists(d_.file("sim")));
}

TEST_F(SharpEdges, ManyChannelsAreRefusedPerGroupAndWideMapsStayBounded) {
  auto wide = [&](int channels, int n, double extent) {
    std::string s = "scan,swipe,t,hand_x,hand_y,x,y";
    for (int c = 0; c < channels; ++c) s += ",prop.c" + std::to_string(c);
    s += "\n";
    for (int i = 0; i < n; ++i) {
      const double x = extent * (i % 7) / 6.0, y = extent * (i / 7) / 6.0;
      char buf[64];
      std::snprintf(buf, sizeof buf, "0,%d,%.2f,%.6f,%.6f,%.6f,%.6f", i / 7, 0.01 * i, x, y, x, y);
      s += buf;
      for (int c = 0; c < channels; ++c) {
        std::snprintf(buf, sizeof buf, ",%.6f", std::sin(x * (c + 1)) + std::cos(y * c));
        s += buf;  // snprintf, not "," + to_string: GCC 12 -O2 warns falsely on that (-Wrestrict)
      }
      s += "\n";
    }
    return s;
  };
  write_text(d_.file("wide.csv"), wide(203, 49, 1.0));
  ASSERT_EQ(run_cli("train --corpus " + q(d_.file("wide.csv")) + " --out " + q(d_.file("wide.hlmap"))).exit_code, 0);
  auto r = run_cli("localize --map " + q(d_.file("wide.hlmap")) + " --log " + q(d_.file("wide.csv")) + " --out " +
                   q(d_.file("o.csv")));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("has 203 channels, more than the limit of 128 per group"));
  // 100 channels over 10 x 10 in: a fine lattice would need ~80 GiB; the registry coarsens it within
  // its memory limit, and the run completes.
  write_text(d_.file("big.csv"), wide(100, 49, 10.0));
  ASSERT_EQ(run_cli("train --corpus " + q(d_.file("big.csv")) + " --out " + q(d_.file("big.hlmap"))).exit_code, 0);
  r = run_cli("localize --map " + q(d_.file("big.hlmap")) + " --log " + q(d_.file("big.csv")) + " --out " +
              q(d_.file("o.csv")) + " --particles 20");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(lines_of(read_text(d_.file("o.csv"))), 50u);
}

TEST_F(SharpEdges, FloatToIntConversionsAreCheckedFirst) {
  auto r = run_cli("evaluate --map " + q(map_) + " --log " + q(log_) + " --out " + q(d_.file("e")) + " --bin-width 1e-300");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("more than the limit of 1e6 bins"));
  r = run_cli("query --map " + q(map_) + " --measurement-row " + q(log_ + ":0") + " --grid 1e-20");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("more than the limit of 4e6 points"));
  write_text(d_.file("big_scan.csv"), kHeader + "9223372036854775807,0,0,0,0,0,0,1,1,1,1\n" + rows(20));
  r = run_cli("train --corpus " + q(d_.file("big_scan.csv")) + " --out " + q(d_.file("x.hlmap")));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("big_scan.csv:2: field 'scan': id out of range"));
  write_text(d_.file("c.csv"), kHeader + rows(30));
  write_text(d_.file("c.csv.json"), R"({"unit": "mm", "feature_center": [1e308, 0]})");
  r = run_cli("train --corpus " + q(d_.file("c.csv")) + " --out " + q(d_.file("x.hlmap")));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("field 'feature_center[0]': length out of range"));
}

TEST_F(SharpEdges, UnusableValuesAreRejectedNotReinterpreted) {
  write_text(d_.file("far.csv"), kHeader + rows(20) + "0,9,1,0,0,1e308,0,1,1,1,1\n");
  auto r = run_cli("train --corpus " + q(d_.file("far.csv")) + " --out " + q(d_.file("x.hlmap")));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("far.csv:22: field 'x': length out of range"));
  write_text(d_.file("jump.csv"), kHeader + rows(5) + "0,0,1,1e300,0,0,0,1,1,1,1\n");
  r = run_cli("localize --map " + q(map_) + " --log " + q(d_.file("jump.csv")) + " --out " + q(d_.file("o.csv")));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("jump.csv:7: field 'hand_x': length out of range"));
  for (const char* bad : {"--sigma-t nan", "--sigma-t -1", "--seed -1", "--seed 1e23", "--seed 0x10", "--k 1e2",
                          "--floor-fraction inf", "--process-var 0x1p-3"}) {
    r = localize(bad);
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.err;
    EXPECT_THAT(r.err, HasSubstr(std::string(bad).substr(0, std::string(bad).find(' ')) + ":")) << bad;
  }
  EXPECT_EQ(localize("--sigma-t auto --model proprio+tactile-gmm").exit_code, 0);
  EXPECT_EQ(localize("--seed 18446744073709551615").exit_code, 0);
  r = run_cli("evaluate --map " + q(map_) + " --log " + q(log_) + " --out " + q(d_.file("e")) + " --bin-width nan");
  EXPECT_EQ(r.exit_code, 2);
  r = run_cli("query --map " + q(map_) + " --measurement-row " + q(log_ + ":0") + " --grid nan");
  EXPECT_EQ(r.exit_code, 2);
  r = run_cli("query --map " + q(map_) + " --measurement-row " + q(log_ + ":0") + " --state 0x10,0");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--state"));
  write_text(d_.file("quoted.csv"), kHeader + rows(20) + "0,0,1,0,0,0,0,\"0.5\"7,1,1,1\n");
  r = run_cli("train --corpus " + q(d_.file("quoted.csv")) + " --out " + q(d_.file("x.hlmap")));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("quoted.csv:22: field 'prop.a': text after the closing quote"));
}

// A map whose first channel name is replaced by `name` (same length), checksum restamped.
std::string with_channel_name(const std::string& map, const std::string& from, const std::string& to) {
  std::string b = map;
  const auto at = b.find(from);
  if (at == std::string::npos || from.size() != to.size()) return b;
  b.replace(at, from.size(), to);
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (std::size_t i = 20; i < b.size() - 8; ++i) {
    h ^= static_cast<unsigned char>(b[i]);
    h *= 0x100000001b3ULL;
  }
  for (int k = 0; k < 8; ++k) b[b.size() - 8 + k] = static_cast<char>((h >> (8 * k)) & 0xff);
  return b;
}

TEST_F(SharpEdges, MapChannelNamesACorpusCouldNotHaveGivenAreCorrupt) {
  const std::string bytes = read_text(map_);
  for (const std::string& bad : {std::string("scan.a"), std::string("prop\0a", 6), std::string("x     ")}) {
    write_text(d_.file("bad.hlmap"), with_channel_name(bytes, "prop.a", bad));
    const auto r = run_cli("info " + q(d_.file("bad.hlmap")));
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_THAT(r.err, HasSubstr("corrupt map file (inconsistent payload): channel name"));
    EXPECT_THAT(r.err, HasSubstr("is not a prop.* or tact.* channel"));
  }
}

// ---- Accepted silently before: each is now a warning or an error naming the likely fix

TEST_F(SharpEdges, ChannelLikeUnknownColumnsWarn) {
  write_text(d_.file("c.csv"), "scan,swipe,t,hand_x,hand_y,x,y,prop.a,prop_gap,note\n" + std::string("0,0,0,0,0,0,0,1,2,a\n") +
                                   "0,0,0,1,1,1,1,2,3,b\n0,0,0,1,0,1,0,3,4,c\n");
  const auto r = run_cli("train --corpus " + q(d_.file("c.csv")) + " --out " + q(d_.file("x.hlmap")) + " --k 2");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("hapticloc train: warning: " + d_.file("c.csv") +
                               ":1: field 'prop_gap': unknown column, ignored; did you mean 'prop.gap'?"));
  EXPECT_THAT(r.err, Not(HasSubstr("'note'")));
}

TEST_F(SharpEdges, SidecarKeyTyposWarn) {
  write_text(log_ + ".json", R"({"units": "mm"})");
  const auto r = localize("");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("warning: " + log_ + ".json: field 'units': unknown key, kept as extra data; did you mean 'unit'?"));
}

TEST_F(SharpEdges, ALogsUnitDefaultsToItsMapsAndAFarEstimateNamesTheUnits) {
  // A millimetre corpus (with a sidecar saying so) and a millimetre log without one: read in mm.
  write_text(d_.file("mm.csv"), kHeader + rows(200, 25.4));
  write_text(d_.file("mm.csv.json"), R"({"unit": "mm"})");
  ASSERT_EQ(run_cli("train --corpus " + q(d_.file("mm.csv")) + " --out " + q(d_.file("mm.hlmap")) + " --k 10").exit_code, 0);
  EXPECT_THAT(run_cli("info " + q(d_.file("mm.hlmap"))).out, HasSubstr("data unit:  mm"));
  write_text(d_.file("mmlog.csv"), kHeader + rows(40, 25.4));
  auto r = run_cli("localize --map " + q(d_.file("mm.hlmap")) + " --log " + q(d_.file("mmlog.csv")) + " --out " + q(d_.file("o.csv")));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, Not(HasSubstr("far outside")));
  // A millimetre log against an inch map: the estimate leaves the map, and the warning says why.
  r = run_cli("localize --map " + q(map_) + " --log " + q(d_.file("mmlog.csv")) + " --out " + q(d_.file("o.csv")) +
              " --process-var 0");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("is far outside the map's states (x in [0, 1], y in [0, 1] in): the log is read in inch "
                               "(the unit of the map's training corpus (the log has no sidecar)), the map's corpus was in inch"));
  EXPECT_THAT(r.err, HasSubstr("within one swipe, more than 3 times the map's diagonal: the log is read in inch"));
  r = run_cli("evaluate --map " + q(map_) + " --log " + q(d_.file("mmlog.csv")) + " --out " + q(d_.file("e")) + " --quiet");
  EXPECT_THAT(r.err, HasSubstr("are far outside the map's"));
}

TEST_F(SharpEdges, OnlyTheChannelsTheModelReadsAreRequired) {
  write_text(d_.file("prop_only.csv"), "scan,swipe,t,hand_x,hand_y,prop.a,prop.b\n0,0,0,0,0,0.1,0.2\n0,0,0.01,0.1,0,0.2,0.2\n");
  auto r = run_cli("localize --map " + q(map_) + " --log " + q(d_.file("prop_only.csv")) + " --out " + q(d_.file("o.csv")) +
                   " --model proprio");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(lines_of(read_text(d_.file("o.csv"))), 3u);
  r = run_cli("localize --map " + q(map_) + " --log " + q(d_.file("prop_only.csv")) + " --out " + q(d_.file("o.csv")) +
              " --model proprio+tactile");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("field 'tact.s.0': channel needed by the expected layout is missing"));
}

TEST_F(SharpEdges, TheMapsKIsTheDefaultOfEveryCommandThatReadsIt) {
  write_text(d_.file("small.csv"), kHeader + rows(18));
  ASSERT_EQ(run_cli("train --corpus " + q(d_.file("small.csv")) + " --out " + q(d_.file("small.hlmap")) + " --k 5").exit_code, 0);
  const std::string m = q(d_.file("small.hlmap"));
  EXPECT_EQ(run_cli("localize --map " + m + " --log " + q(log_) + " --out " + q(d_.file("o.csv"))).exit_code, 0);
  EXPECT_EQ(run_cli("query --map " + m + " --measurement-row " + q(log_ + ":3") + " --state 0.5,0.5").exit_code, 0);
  EXPECT_EQ(run_cli("analyze --map " + m + " --out " + q(d_.file("a")) + " --sensor s --grid 0.2").exit_code, 0);
  EXPECT_THAT(read_text(d_.file("a/analysis.json")), HasSubstr("\"k\": 5"));
  const auto r = run_cli("localize --map " + m + " --log " + q(log_) + " --out " + q(d_.file("o.csv")) + " --k 30");
  EXPECT_EQ(r.exit_code, 2);  // a --k given still wins, and is checked against the map
  EXPECT_THAT(r.err, HasSubstr("--k 30 is larger than the map (18 training pairs); the map was trained with k = 5"));
}

}  // namespace
}  // namespace hapticloc
