#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "hapticloc/core/channels.hpp"
#include "hapticloc/core/error.hpp"

namespace hapticloc {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

ChannelLayout example() {
  return ChannelLayout({"prop.d_index_middle", "prop.d_index_thumb", "tact.middle_tip.0", "tact.middle_tip.1",
                        "tact.index_tip.0", "tact.middle_tip.2", "prop.d_middle_thumb"});
}

TEST(ChannelLayout, IndexOf) {
  const auto l = example();
  EXPECT_EQ(l.size(), 7u);
  EXPECT_EQ(l.index_of("tact.index_tip.0"), 4u);
  EXPECT_FALSE(l.index_of("tact.index_tip.1").has_value());
}

TEST(ChannelLayout, SelectExactAndPrefixInLayoutOrderWithoutDuplicates) {
  const auto l = example();
  EXPECT_THAT(l.select("prop.*"), ElementsAre(0, 1, 6));
  EXPECT_THAT(l.select("tact.middle_tip.*"), ElementsAre(2, 3, 5));
  EXPECT_THAT(l.select("prop.d_middle_thumb, tact.*"), ElementsAre(2, 3, 4, 5, 6));
  EXPECT_THAT(l.select("tact.*,tact.middle_tip.1"), ElementsAre(2, 3, 4, 5));  // no duplicates
  EXPECT_THAT(l.select("*"), ElementsAre(0, 1, 2, 3, 4, 5, 6));
}

TEST(ChannelLayout, SelectNamesTheTermThatMatchesNothing) {
  const auto l = example();
  try {
    l.select("prop.*,tact.ring_tip.*");
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("'tact.ring_tip.*'"));
  }
  EXPECT_THROW(l.select("prop.d_index"), ConfigError);  // exact names are not prefixes
}

TEST(ChannelLayout, TactileSensorsInOrderOfFirstAppearance) {
  EXPECT_THAT(example().tactile_sensors(), ElementsAre("middle_tip", "index_tip"));
  EXPECT_TRUE(ChannelLayout({"prop.a"}).tactile_sensors().empty());
}

TEST(ChannelLayout, DuplicatesAreRejected) {
  try {
    ChannelLayout({"prop.a", "prop.b", "prop.a"});
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("'prop.a'"));
  }
}

TEST(ChannelLayout, MeasurementColumns) {
  EXPECT_TRUE(ChannelLayout::is_measurement_column("prop.d"));
  EXPECT_TRUE(ChannelLayout::is_measurement_column("tact.s.0"));
  EXPECT_FALSE(ChannelLayout::is_measurement_column("prop."));
  EXPECT_FALSE(ChannelLayout::is_measurement_column("hand_x"));
  EXPECT_FALSE(ChannelLayout::is_measurement_column("x"));
  EXPECT_FALSE(ChannelLayout::is_measurement_column("proper"));
}

TEST(ChannelLayout, Equality) {
  EXPECT_EQ(example(), example());
  EXPECT_NE(example(), ChannelLayout({"prop.a"}));
}

}  // namespace
}  // namespace hapticloc
