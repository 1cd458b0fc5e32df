#include <gtest/gtest.h>

#include "hapticloc/core/error.hpp"

namespace hapticloc {
namespace {

TEST(InputError, FullLocation) {
  const InputError e("test.csv", 17, "prop.d_index_thumb", "expected a number, got 'abc'");
  EXPECT_STREQ(e.what(), "test.csv:17: field 'prop.d_index_thumb': expected a number, got 'abc'");
  EXPECT_EQ(e.file(), "test.csv");
  EXPECT_EQ(e.line(), 17u);
  EXPECT_EQ(e.field(), "prop.d_index_thumb");
  EXPECT_EQ(e.reason(), "expected a number, got 'abc'");
}

TEST(InputError, PartsOmittedWhenAbsent) {
  EXPECT_STREQ(InputError("map.bin", 0, "", "corrupt").what(), "map.bin: corrupt");
  EXPECT_STREQ(InputError("a.json", 0, "unit", "bad").what(), "a.json: field 'unit': bad");
  EXPECT_STREQ(InputError("a.csv", 3, "", "ragged").what(), "a.csv:3: ragged");
  EXPECT_EQ(format_input_error("", 0, "", "x"), "<input>: x");
}

TEST(InputError, IsARuntimeError) {
  try {
    throw InputError("f", 1, "", "r");
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "f:1: r");
  }
}

}  // namespace
}  // namespace hapticloc
