// Filter faults (issue 4) through the CLI: NaN rows, a truncated log and a localize stream killed
// half-way.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "support/cli_support.hpp"
#include "support/test_support.hpp"

namespace hapticloc {
namespace {

using testing::read_text;
using testing::run_cli;
using testing::TempDir;
using testing::write_text;
using ::testing::HasSubstr;


const std::string kHeader = "scan,swipe,t,hand_x,hand_y,x,y,prop.a,prop.b\n";

std::string grid_csv(int n, double y0 = 0.0) {
  std::string s;
  char buf[200];
  for (int i = 0; i < n; ++i) {
    const double x = 0.02 * (i % 50), y = y0 + 0.05 * (i / 50);
    std::snprintf(buf, sizeof buf, "0,%d,%.3f,%.4f,%.4f,%.4f,%.4f,%.5f,%.5f\n", i / 50, 0.01 * (i % 50), x, y, x, y,
                  x + 0.3 * y, y - 0.2 * x);
    s += buf;
  }
  return s;
}

class CliFaults : public ::testing::Test {
 protected:
  void SetUp() override {
    map_ = d_.file("m.hlmap");
    write_text(d_.file("train.csv"), kHeader + grid_csv(1000));
    ASSERT_EQ(run_cli("train --corpus '" + d_.file("train.csv") + "' --out '" + map_ + "'").exit_code, 0);
  }
  static std::vector<std::string> lines(const std::string& text) {
    std::vector<std::string> out;
    std::stringstream ss(text);
    for (std::string l; std::getline(ss, l);) out.push_back(l);
    return out;
  }
  static int fields(const std::string& line) { return static_cast<int>(std::count(line.begin(), line.end(), ',')) + 1; }
  TempDir d_;
  std::string map_;
};

TEST_F(CliFaults, RowWithANaNChannelIsSkippedWithAWarningAndCounted) {
  const std::string log = d_.file("log.csv"), out = d_.file("out.csv");
  std::string body = grid_csv(10, 0.5);
  // Row 4 (line 5): NaN in a channel; row 7 (line 8): an empty channel field.
  std::vector<std::string> l = lines(body);
  l[3] = "0,0,0.03,0.06,0.5,0.06,0.5,nan,0.48";
  l[6] = "0,0,0.06,0.12,0.5,0.12,0.5,0.27,";
  std::string csv = kHeader;
  for (const auto& s : l) csv += s + "\n";
  write_text(log, csv);
  const auto r = run_cli("localize --map '" + map_ + "' --log '" + log + "' --out '" + out + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("warning: " + log + ":5: non-finite measurement, row skipped"));
  EXPECT_THAT(r.err, HasSubstr("warning: " + log + ":8: non-finite measurement, row skipped"));
  EXPECT_THAT(r.err, HasSubstr("10 rows, 2 skipped"));
  const auto o = lines(read_text(out));
  ASSERT_EQ(o.size(), 11u);
  for (std::size_t i = 1; i < o.size(); ++i) {
    // Column 12 is `skipped` (then log_evidence, resampled).
    std::vector<std::string> f;
    std::stringstream ss(o[i]);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    ASSERT_EQ(f.size(), 15u) << o[i];
    EXPECT_EQ(f[12], (i == 4 || i == 7) ? "1" : "0") << o[i];
    EXPECT_EQ(o[i].find("nan"), std::string::npos) << o[i];
  }
}

TEST_F(CliFaults, LogEndingInATruncatedLineIsProcessedUpToIt) {
  const std::string log = d_.file("log.csv"), out = d_.file("out.csv");
  write_text(log, kHeader + grid_csv(10, 0.5) + "0,0,0.1,0.2,0.5");  // writer killed mid-line
  const auto r = run_cli("localize --map '" + map_ + "' --log '" + log + "' --out '" + out + "'");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr(log + ":12: truncated line"));
  EXPECT_THAT(r.err, HasSubstr("10 rows, 0 skipped"));
  EXPECT_EQ(lines(read_text(out)).size(), 11u);
}

TEST_F(CliFaults, LocalizeStreamKilledHalfWayLeavesCompleteLinesOnly) {
  const std::string out = d_.file("out.csv");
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
    // Streamed to standard output (a file --out is written to a temporary and renamed when complete).
    const int file = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(file, 1);
    ::execl(HAPTICLOC_CLI, HAPTICLOC_CLI, "localize", "--map", map_.c_str(), "--log", "-", "--out", "-",
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::close(in_pipe[0]);
  auto feed = [&](const std::string& s) { ASSERT_EQ(::write(in_pipe[1], s.data(), s.size()), static_cast<ssize_t>(s.size())); };
  feed(kHeader);
  const auto body = lines(grid_csv(200, 0.5));
  // Feed rows, the last one only half, and wait until localize has answered every complete row.
  for (std::size_t i = 0; i < 40; ++i) feed(body[i] + "\n");
  feed(body[40].substr(0, 12));
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (lines(read_text(out)).size() < 41 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ::close(in_pipe[1]);
  EXPECT_TRUE(WIFSIGNALED(status));
  const std::string text = read_text(out);
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n') << "the last line is incomplete";
  const auto o = lines(text);
  EXPECT_EQ(o.size(), 41u);  // header + one line per complete input row
  for (const auto& l : o) EXPECT_EQ(fields(l), 15) << l;
}

}  // namespace
}  // namespace hapticloc
