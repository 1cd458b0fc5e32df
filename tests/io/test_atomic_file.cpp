#include <gmock/gmock.h>
#include <gtest/gtest.h>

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

TEST(AtomicFile, UnwritableDirectoryIsAnInputErrorNamingThePath) {
  TempDir dir;
  const std::string path = dir.file("no/such/dir/out.txt");
  try {
    AtomicFile f(path);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_THAT(e.reason(), ::testing::HasSubstr("cannot write"));
  }
}

}  // namespace
}  // namespace hapticloc
