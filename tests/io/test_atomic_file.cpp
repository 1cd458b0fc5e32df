#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <filesystem>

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
