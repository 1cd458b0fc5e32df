// Path checks done before a command reads or writes anything (issue 11): inputs are files, and no
// output names an input, whatever the spelling.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "hapticloc/core/error.hpp"
#include "hapticloc/io/paths.hpp"
#include "support/test_support.hpp"

namespace hapticloc {
namespace {

using testing::TempDir;
using testing::write_text;
using ::testing::HasSubstr;

TEST(Paths, InputsMustBeReadableFiles) {
  TempDir d;
  write_text(d.file("f.csv"), "x");
  EXPECT_NO_THROW(require_input_file(d.file("f.csv")));
  EXPECT_NO_THROW(require_input_file("-"));
  EXPECT_NO_THROW(require_input_file("/dev/null"));
  try {
    require_input_file(d.path().string());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), d.path().string());
    EXPECT_EQ(e.reason(), "is a directory, expected a file");
  }
  try {
    require_input_file(d.file("missing.csv"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.reason(), "no such file");
  }
}

TEST(Paths, SameFileSeesThroughSpellingsLinksAndHardLinks) {
  TempDir d;
  write_text(d.file("a.csv"), "x");
  std::filesystem::create_directory(d.file("sub"));
  std::filesystem::create_symlink(d.file("a.csv"), d.file("link.csv"));
  std::filesystem::create_hard_link(d.file("a.csv"), d.file("hard.csv"));
  EXPECT_TRUE(same_file(d.file("a.csv"), d.file("sub/../a.csv")));
  EXPECT_TRUE(same_file(d.file("a.csv"), d.file("./link.csv")));
  EXPECT_TRUE(same_file(d.file("a.csv"), d.file("hard.csv")));
  EXPECT_TRUE(same_file(d.file("new.csv"), d.file("sub/../new.csv")));  // neither exists yet
  EXPECT_FALSE(same_file(d.file("a.csv"), d.file("b.csv")));
}

TEST(Paths, AnOutputNamingAnInputIsRefused) {
  TempDir d;
  write_text(d.file("log.csv"), "x");
  try {
    refuse_outputs_over_inputs({{"--out", d.file("sub/../log.csv")}}, {{"--log", d.file("log.csv")}});
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("is the same file as the input --log"));
  }
  EXPECT_NO_THROW(refuse_outputs_over_inputs({{"--out", "-"}}, {{"--log", "-"}}));
  EXPECT_NO_THROW(refuse_outputs_over_inputs({{"--out", d.file("o.csv")}}, {{"--log", d.file("log.csv")}}));
  EXPECT_NO_THROW(refuse_outputs_over_inputs({{"--out", "/dev/null"}}, {{"--log", "/dev/null"}}));  // not a file
  EXPECT_NO_THROW(refuse_outputs_over_inputs({{"--out", d.file("x.json")}}, {{"sidecar", d.file("x.json")}}));  // absent
}

}  // namespace
}  // namespace hapticloc
