#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "hapticloc/core/error.hpp"
#include "hapticloc/io/atomic_file.hpp"
#include "support/test_support.hpp"

namespace hapticloc {
namespace {

using testing::read_text;
using testing::TempDir;
using testing::write_text;

std::size_t count_files(const std::filesystem::path& dir) {
  std::size_t n = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) n += e.is_regular_file();
  return n;
}

TEST(AtomicFile, CommitReplacesTargetAndLeavesNoTemporary) {
  TempDir dir;
  const std::string path = dir.file("out.txt");
  write_text(path, "old");
  {
    AtomicFile f(path);
    f.stream() << "new content";
    EXPECT_EQ(read_text(path), "old");  // the target is untouched until commit
    EXPECT_EQ(count_files(dir.path()), 2u);
    f.commit();
  }
  EXPECT_EQ(read_text(path), "new content");
  EXPECT_EQ(count_files(dir.path()), 1u);
}

TEST(AtomicFile, AbortLeavesNeitherTemporaryNorTarget) {
  TempDir dir;
  const std::string path = dir.file("out.bin");
  try {
    AtomicFile f(path, true);
    f.stream() << "half written";
    throw std::runtime_error("killed mid-write");
  } catch (const std::runtime_error&) {
  }
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_EQ(count_files(dir.path()), 0u);
}

TEST(AtomicFile, AbortKeepsThePreviousFile) {
  TempDir dir;
  const std::string path = dir.file("keep.txt");
  write_text(path, "previous");
  { AtomicFile f(path); f.stream() << "never committed"; }
  EXPECT_EQ(read_text(path), "previous");
  EXPECT_EQ(count_files(dir.path()), 1u);
}

TEST(AtomicFile, ContentLivesInTheTemporaryUntilCommitRenamesIt) {
  TempDir dir;
  const std::string path = dir.file("out.txt");
  write_text(path, "old");
  AtomicFile f(path);
  EXPECT_EQ(f.temporary_path(), path + ".tmp." + std::to_string(::getpid()));
  f.stream() << "new content";
  f.stream().flush();
  EXPECT_EQ(read_text(f.temporary_path()), "new content");
  EXPECT_EQ(read_text(path), "old");
  f.commit();
  EXPECT_FALSE(std::filesystem::exists(f.temporary_path()));
  EXPECT_EQ(read_text(path), "new content");
  f.commit();  // idempotent
  EXPECT_EQ(read_text(path), "new content");
}

TEST(AtomicFile, CommitInTheCurrentDirectorySyncsIt) {
  // A bare file name: the directory to sync is ".".
  TempDir dir;
  const auto cwd = std::filesystem::current_path();
  std::filesystem::current_path(dir.path());
  {
    AtomicFile f("bare.txt");
    f.stream() << "x";
    EXPECT_NO_THROW(f.commit());
  }
  std::filesystem::current_path(cwd);
  EXPECT_EQ(read_text(dir.file("bare.txt")), "x");
}

// A directory that appears under the target's name after the temporary was opened (an existing
// directory is refused up front): the rename fails with an OutputError and leaves no temporary.
TEST(AtomicFile, RenameOntoADirectoryFailsWithAnOutputErrorAndNoTemporary) {
  TempDir dir;
  const std::string path = dir.file("taken");
  AtomicFile f(path);
  std::filesystem::create_directories(std::filesystem::path(path) / "child");
  f.stream() << "data";
  try {
    f.commit();
    FAIL();
  } catch (const OutputError& e) {
    EXPECT_EQ(e.path(), path);
    EXPECT_THAT(e.what(), ::testing::HasSubstr("cannot rename"));
  }
  EXPECT_FALSE(std::filesystem::exists(f.temporary_path()));
}

// A process killed at a known point of a write (the child blocks on a pipe after writing half its
// content, before commit; the parent kills it there): the target keeps its old content.
TEST(AtomicFile, ProcessKilledMidWriteLeavesTheOldContent) {
  TempDir dir;
  const std::string path = dir.file("map.bin");
  write_text(path, "old complete content");
  int ready[2], hold[2];
  ASSERT_EQ(::pipe(ready), 0);
  ASSERT_EQ(::pipe(hold), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    try {
      AtomicFile f(path, true);
      f.stream() << std::string(1 << 16, 'n');
      f.stream().flush();
      char c = 1;
      if (::write(ready[1], &c, 1) != 1) ::_exit(3);
      (void)!::read(hold[0], &c, 1);  // never returns: the parent kills this process here
      f.stream() << std::string(1 << 16, 'n');
      f.commit();
    } catch (...) {
      ::_exit(4);
    }
    ::_exit(0);
  }
  ::close(ready[1]);  // so a child that dies early ends the read below
  char c = 0;
  ASSERT_EQ(::read(ready[0], &c, 1), 1);
  const std::string tmp = path + ".tmp." + std::to_string(pid);
  EXPECT_EQ(read_text(tmp).size(), std::size_t{1} << 16);  // the half-written temporary exists
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFSIGNALED(status));
  EXPECT_EQ(read_text(path), "old complete content");
  for (int fd : {ready[0], hold[0], hold[1]}) ::close(fd);
}

TEST(AtomicFile, ProcessKilledRightAfterCommitLeavesTheCompleteNewContent) {
  TempDir dir;
  const std::string path = dir.file("map.bin");
  write_text(path, "old");
  int ready[2], hold[2];
  ASSERT_EQ(::pipe(ready), 0);
  ASSERT_EQ(::pipe(hold), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    try {
      AtomicFile f(path, true);
      f.stream() << std::string(1 << 17, 'n');
      f.commit();
    } catch (...) {
      ::_exit(4);
    }
    char c = 1;
    if (::write(ready[1], &c, 1) != 1) ::_exit(3);
    (void)!::read(hold[0], &c, 1);  // the parent kills this process here
    ::_exit(0);
  }
  ::close(ready[1]);  // so a child that dies early ends the read below
  char c = 0;
  ASSERT_EQ(::read(ready[0], &c, 1), 1);
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  EXPECT_EQ(read_text(path), std::string(1 << 17, 'n'));
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp." + std::to_string(pid)));
  for (int fd : {ready[0], hold[0], hold[1]}) ::close(fd);
}

TEST(AtomicFile, UnwritableDirectoryIsAnOutputErrorNamingThePath) {
  TempDir dir;
  const std::string path = dir.file("no/such/dir/out.txt");
  try {
    AtomicFile f(path);
    FAIL();
  } catch (const OutputError& e) {
    EXPECT_EQ(e.path(), path);
    EXPECT_THAT(e.what(), ::testing::HasSubstr("cannot write"));
  }
}

// Issue 11: a write error (here ENOSPC from /dev/full) is an error, never a silent loss.
TEST(AtomicFile, WriteErrorOfADeviceIsAnOutputError) {
  AtomicFile f("/dev/full");
  EXPECT_TRUE(f.direct());
  f.stream() << std::string(1 << 16, 'x');
  EXPECT_THROW(f.commit(), OutputError);
}

// Issue 11: the rename never replaces a special file or a link.
TEST(AtomicFile, DevicesAreWrittenInPlaceAndLinksKeepTheirTarget) {
  {
    AtomicFile f("/dev/null");
    EXPECT_TRUE(f.direct());
    f.stream() << "discarded";
    f.commit();
  }
  struct stat st {};
  ASSERT_EQ(::stat("/dev/null", &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));

  TempDir dir;
  write_text(dir.file("real.txt"), "old");
  std::filesystem::create_symlink(dir.file("real.txt"), dir.file("link.txt"));
  {
    AtomicFile f(dir.file("link.txt"));
    EXPECT_FALSE(f.direct());
    f.stream() << "new";
    f.commit();
  }
  EXPECT_TRUE(std::filesystem::is_symlink(dir.file("link.txt")));
  EXPECT_EQ(read_text(dir.file("real.txt")), "new");

  std::filesystem::create_directory(dir.file("sub"));
  EXPECT_THROW(AtomicFile f(dir.file("sub")), OutputError);
  std::filesystem::create_symlink(dir.file("missing"), dir.file("dangling"));
  EXPECT_THROW(AtomicFile f(dir.file("dangling")), OutputError);
}

}  // namespace
}  // namespace hapticloc
