// Writes are atomic (temporary file + rename): a killed `train` never leaves a half-written map, and
// every output of train, evaluate and simulate appears complete or not at all.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>

#include "support/test_support.hpp"

namespace hapticloc {
namespace {

namespace fs = std::filesystem;
using testing::read_text;
using testing::run_cli;
using testing::TempDir;
using testing::write_text;

std::string corpus(int n) {
  std::string s = "scan,swipe,t,hand_x,hand_y,x,y,prop.a,prop.b,prop.c\n";
  char buf[200];
  for (int i = 0; i < n; ++i) {
    const double x = 0.001 * (i % 1000), y = 0.01 * (i / 1000);
    std::snprintf(buf, sizeof buf, "0,%d,%.3f,%.4f,%.4f,%.4f,%.4f,%.5f,%.5f,%.5f\n", i / 1000, 0.01 * (i % 1000), x, y, x, y,
                  x + y, x - y, x * y);
    s += buf;
  }
  return s;
}

TEST(AtomicWrites, KilledTrainNeverLeavesAHalfWrittenMap) {
  TempDir d;
  const std::string big = d.file("big.csv"), small = d.file("small.csv"), map = d.file("m.hlmap");
  write_text(big, corpus(60000));
  write_text(small, corpus(2000));
  ASSERT_EQ(run_cli("train --corpus '" + small + "' --out '" + map + "'").exit_code, 0);
  const std::string old_map = read_text(map);
  // Retrain over the existing map and kill it at several points of its run: the map is always
  // either the old one or a complete new one.
  for (int delay_ms : {20, 80, 200, 500, 1000}) {
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      std::freopen("/dev/null", "w", stderr);
      ::execl(HAPTICLOC_CLI, HAPTICLOC_CLI, "train", "--corpus", big.c_str(), "--out", map.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    const auto r = run_cli("info '" + map + "'");
    EXPECT_EQ(r.exit_code, 0) << "after a kill at " << delay_ms << " ms: " << r.err;
    // Old bytes, or a complete new map (the kill came after the rename).
    const std::string now = read_text(map);
    if (now != old_map) {
      EXPECT_GT(now.size(), old_map.size());
    }
  }
}

TEST(AtomicWrites, OutputsOfEveryCommandAreCompleteAndNoTemporaryRemains) {
  TempDir d;
  const std::string sim = d.file("sim");
  auto r = run_cli("simulate --feature bump --seed 2 --train-scans 1 --out '" + sim + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_cli("train --corpus '" + sim + "/train.csv' --out '" + sim + "/m.hlmap'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_cli("evaluate --quiet --map '" + sim + "/m.hlmap' --log '" + sim + "/test.csv' --out '" + sim + "' --threads 1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"train.csv", "train.csv.json", "test.csv", "test.csv.json", "m.hlmap", "curve.csv", "summary.json"})
    EXPECT_TRUE(fs::exists(fs::path(sim) / f)) << f;
  for (const auto& e : fs::directory_iterator(sim))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << "temporary left: " << e.path();
  const std::string curve = read_text(sim + "/curve.csv");
  EXPECT_EQ(curve.back(), '\n');
}

}  // namespace
}  // namespace hapticloc
