// Writes are atomic (temporary file + rename): a `train` killed inside its write never leaves a
// half-written map, and every output of train, evaluate and simulate appears complete or not at all.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>

#include "support/cli_support.hpp"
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

// Deterministic kill inside the write: the temporary `train` will write (`m.hlmap.tmp.<its pid>`) is
// made a FIFO before the child execs, so `train` blocks in the middle of writing the map until this
// test reads from it; the test reads the first bytes and kills it there.
TEST(AtomicWrites, TrainKilledInsideItsMapWriteLeavesTheOldMap) {
  TempDir d;
  const std::string small = d.file("small.csv"), other = d.file("other.csv"), map = d.file("m.hlmap");
  write_text(small, corpus(2000));
  write_text(other, corpus(3000));
  ASSERT_EQ(run_cli("train --corpus '" + small + "' --out '" + map + "'").exit_code, 0);
  const std::string old_map = read_text(map);
  int go[2];
  ASSERT_EQ(::pipe(go), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::close(go[1]);
    char c;
    if (::read(go[0], &c, 1) != 1) ::_exit(126);
    std::freopen("/dev/null", "w", stderr);
    ::execl(HAPTICLOC_CLI, HAPTICLOC_CLI, "train", "--corpus", other.c_str(), "--out", map.c_str(),
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::close(go[0]);
  const std::string tmp = map + ".tmp." + std::to_string(pid);
  ASSERT_EQ(::mkfifo(tmp.c_str(), 0600), 0);
  ASSERT_EQ(::write(go[1], "x", 1), 1);
  ::close(go[1]);
  // Non-blocking, so a `train` that never opens its temporary (writes elsewhere) ends the wait.
  const int fd = ::open(tmp.c_str(), O_RDONLY | O_NONBLOCK);
  ASSERT_GE(fd, 0);
  char head[16];
  std::size_t got = 0;
  int status = 0;
  bool exited = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);  // a hang guard only
  while (got < sizeof head && !exited && std::chrono::steady_clock::now() < deadline) {
    const ssize_t n = ::read(fd, head + got, sizeof head - got);
    if (n > 0) {
      got += static_cast<std::size_t>(n);
      continue;
    }
    exited = ::waitpid(pid, &status, WNOHANG) == pid;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (!exited) {
    ASSERT_EQ(::kill(pid, SIGKILL), 0);
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  }
  ::close(fd);
  ASSERT_EQ(got, sizeof head) << "train did not write its map through the temporary " << tmp;
  EXPECT_EQ(std::string(head, 7), "HAPTMAP");  // killed while writing the map
  EXPECT_TRUE(WIFSIGNALED(status));
  EXPECT_EQ(read_text(map), old_map);
  const auto r = run_cli("info '" + map + "'");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, ::testing::HasSubstr("pairs:      2000"));
  // Unhindered, the same retraining replaces the map with the complete new one.
  std::filesystem::remove(tmp);
  ASSERT_EQ(run_cli("train --corpus '" + other + "' --out '" + map + "'").exit_code, 0);
  EXPECT_THAT(run_cli("info '" + map + "'").out, ::testing::HasSubstr("pairs:      3000"));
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
