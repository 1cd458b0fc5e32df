#include <gmock/gmock.h>
#include <cmath>
#include <gtest/gtest.h>

#include "hapticloc/core/error.hpp"
#include "hapticloc/io/sidecar.hpp"
#include "support/test_support.hpp"

namespace hapticloc {
namespace {

using ::testing::HasSubstr;
using nlohmann::json;
using testing::TempDir;
using testing::write_text;

InputError from_json_error(const std::string& text) {
  try {
    sidecar_from_json(json::parse(text), "s.json");
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "expected an InputError for " << text;
  return InputError("", 0, "", "none");
}

TEST(Sidecar, InchesPerUnit) {
  EXPECT_EQ(inches_per_unit("inch"), 1.0);
  EXPECT_EQ(inches_per_unit("in"), 1.0);
  EXPECT_DOUBLE_EQ(inches_per_unit("mm") * 25.4, 1.0);
  EXPECT_DOUBLE_EQ(inches_per_unit("cm") * 2.54, 1.0);
  EXPECT_DOUBLE_EQ(inches_per_unit("m") * 0.0254, 1.0);
  try {
    inches_per_unit("ft");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("inch, in, mm, cm, m"));
  }
}

TEST(Sidecar, DefaultsWhenEmpty) {
  const Sidecar s = sidecar_from_json(json::object(), "s.json");
  EXPECT_EQ(s.unit, "inch");
  EXPECT_TRUE(s.feature.empty());
  EXPECT_FALSE(s.feature_center);
  EXPECT_EQ(s.swipe_direction, (Point2{1.0, 0.0}));
  EXPECT_TRUE(s.on_feature.empty());
  EXPECT_FALSE(s.hand);
  EXPECT_TRUE(s.extra.empty());
}

TEST(Sidecar, TinyDirectionNormalizesWithoutOverflow) {
  const Sidecar s = sidecar_from_json(json::parse(R"({"swipe_direction": [5e-324, 5e-324]})"), "s.json");
  EXPECT_NEAR(norm(s.swipe_direction), 1.0, 0.5);  // denormal inputs: finite, roughly unit
  EXPECT_TRUE(std::isfinite(s.swipe_direction.x));
}

const char* const kMmSidecar = R"({
  "unit": "mm",
  "feature": "bump",
  "feature_center": [25.4, -12.7],
  "feature_radius": 12.7,
  "swipe_direction": [0, -2],
  "on_feature": {"discs": [{"center": {"x": 0, "y": 25.4}, "radius": 25.4}],
                 "boxes": [{"x_min": -254, "y_min": 0, "x_max": 254, "y_max": 50.8}]},
  "hand": {"sensor_offsets": {"index_tip": [0, 30.48], "middle_tip": [-12.7, 30.48]}},
  "simulator": {"seed": 42, "noise": 0.01},
  "comment": "anything else is kept"
})";

TEST(Sidecar, ReadsAndConvertsMillimetresToInches) {
  const Sidecar s = sidecar_from_json(json::parse(kMmSidecar), "s.json");
  EXPECT_EQ(s.unit, "mm");
  EXPECT_EQ(s.feature, "bump");
  EXPECT_DOUBLE_EQ(s.feature_center->x, 1.0);
  EXPECT_DOUBLE_EQ(s.feature_center->y, -0.5);
  EXPECT_DOUBLE_EQ(*s.feature_radius, 0.5);
  EXPECT_EQ(s.swipe_direction, (Point2{0.0, -1.0}));  // normalized, not scaled
  ASSERT_EQ(s.on_feature.discs.size(), 1u);
  EXPECT_DOUBLE_EQ(s.on_feature.discs[0].center.y, 1.0);
  EXPECT_DOUBLE_EQ(s.on_feature.discs[0].radius, 1.0);
  ASSERT_EQ(s.on_feature.boxes.size(), 1u);
  EXPECT_DOUBLE_EQ(s.on_feature.boxes[0].x_min, -10.0);
  EXPECT_DOUBLE_EQ(s.on_feature.boxes[0].y_max, 2.0);
  ASSERT_TRUE(s.hand);
  EXPECT_DOUBLE_EQ(s.hand->sensor_offsets.at("index_tip").y, 1.2);
  EXPECT_DOUBLE_EQ(s.hand->sensor_offsets.at("middle_tip").x, -0.5);
  EXPECT_EQ(s.extra["simulator"]["seed"], 42);
  EXPECT_EQ(s.extra["comment"], "anything else is kept");
  EXPECT_FALSE(s.extra.contains("unit"));
}

TEST(Sidecar, FileRoundTripInInches) {
  TempDir dir;
  const std::string path = dir.file("c.csv.json");
  write_text(path, kMmSidecar);
  const Sidecar a = read_sidecar(path);
  write_sidecar(dir.file("out.json"), a);
  const Sidecar b = read_sidecar(dir.file("out.json"));
  EXPECT_EQ(b.unit, "inch");
  EXPECT_EQ(b.feature, a.feature);
  EXPECT_EQ(b.feature_center, a.feature_center);  // exact: JSON doubles round-trip
  EXPECT_EQ(b.feature_radius, a.feature_radius);
  EXPECT_EQ(b.swipe_direction, a.swipe_direction);
  EXPECT_EQ(b.on_feature.discs[0].center, a.on_feature.discs[0].center);
  EXPECT_EQ(b.on_feature.discs[0].radius, a.on_feature.discs[0].radius);
  EXPECT_EQ(b.on_feature.boxes[0].x_min, a.on_feature.boxes[0].x_min);
  EXPECT_EQ(b.on_feature.boxes[0].y_max, a.on_feature.boxes[0].y_max);
  EXPECT_EQ(b.hand->sensor_offsets, a.hand->sensor_offsets);
  EXPECT_EQ(b.extra, a.extra);
  EXPECT_EQ(sidecar_to_json(b), sidecar_to_json(a));
}

TEST(SidecarErrors, UnknownUnitNamesFieldAndValidUnits) {
  const auto e = from_json_error(R"({"unit": "furlong"})");
  EXPECT_EQ(e.file(), "s.json");
  EXPECT_EQ(e.field(), "unit");
  EXPECT_THAT(e.reason(), HasSubstr("'furlong'"));
  EXPECT_THAT(e.reason(), HasSubstr("inch, in, mm, cm, m"));
  EXPECT_EQ(from_json_error(R"({"unit": 25.4})").field(), "unit");
}

TEST(SidecarErrors, WrongTypesNameTheKey) {
  EXPECT_EQ(from_json_error(R"({"feature": 3})").field(), "feature");
  EXPECT_EQ(from_json_error(R"({"feature_center": [1]})").field(), "feature_center");
  EXPECT_EQ(from_json_error(R"({"feature_center": [1, "a"]})").field(), "feature_center[1]");
  EXPECT_EQ(from_json_error(R"({"feature_radius": -1})").field(), "feature_radius");
  EXPECT_EQ(from_json_error(R"({"swipe_direction": [0, 0]})").field(), "swipe_direction");
  EXPECT_EQ(from_json_error(R"({"on_feature": []})").field(), "on_feature");
  EXPECT_EQ(from_json_error(R"({"on_feature": {"disks": []}})").field(), "on_feature.disks");
  EXPECT_EQ(from_json_error(R"({"on_feature": {"discs": [{"center": [0, 0]}]}})").field(),
            "on_feature.discs[0].radius");
  EXPECT_EQ(from_json_error(R"({"on_feature": {"boxes": [{"x_min": 1, "y_min": 0, "x_max": 0, "y_max": 1}]}})").field(),
            "on_feature.boxes[0]");
  EXPECT_EQ(from_json_error(R"({"hand": {"sensor_offsets": {"index_tip": "up"}}})").field(),
            "hand.sensor_offsets.index_tip");
  EXPECT_EQ(from_json_error("[1, 2]").field(), "");
  EXPECT_EQ(from_json_error(R"({"unit": "m", "feature_center": [1e308, 0]})").field(), "feature_center[0]");
  EXPECT_EQ(from_json_error(R"({"unit": "m", "feature_radius": 1e308})").field(), "feature_radius");
}

TEST(SidecarErrors, MalformedJsonNamesFileAndLine) {
  TempDir dir;
  const std::string path = dir.file("bad.json");
  write_text(path, "{\n  \"unit\": \"mm\",\n  \"feature\": bump\n}\n");
  try {
    read_sidecar(path);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.line(), 3u);
    EXPECT_THAT(e.reason(), HasSubstr("malformed JSON"));
  }
  EXPECT_THROW(read_sidecar(dir.file("missing.json")), InputError);
}

// Issue 11: a sidecar nested 100,000 levels deep overflowed the stack (SIGSEGV) when converted.
TEST(SidecarErrors, NestingDeeperThanTheLimitIsAnErrorNotACrash) {
  TempDir d;
  const std::string deep = "{\"extra\": " + std::string(100000, '[') + std::string(100000, ']') + "}";
  write_text(d.file("s.json"), deep);
  try {
    read_sidecar(d.file("s.json"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), d.file("s.json"));
    EXPECT_THAT(e.reason(), HasSubstr("nested deeper than 64 levels"));
  }
  // Already-parsed JSON (a library caller) is checked without recursion too.
  json j = json::array();
  for (int i = 0; i < 200; ++i) j = json::array({j});
  EXPECT_THROW(sidecar_from_json(json{{"extra", j}}, "s.json"), InputError);
  json ok = json::array();
  for (int i = 0; i < 60; ++i) ok = json::array({ok});
  EXPECT_NO_THROW(sidecar_from_json(json{{"extra", ok}}, "s.json"));
}

// Issue 11: "units" (meant "unit") went to `extra` without a word and the data was read as inches.
TEST(Sidecar, KeyTyposWarnWithTheLikelyKey) {
  std::vector<std::string> warnings;
  const Sidecar s = sidecar_from_json(json::parse(R"({"units": "mm", "Feature": "bump", "seed": 3, "simulator": {}})"),
                                      "s.json", &warnings);
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_EQ(warnings[0], "s.json: field 'Feature': unknown key, kept as extra data; did you mean 'feature'?");
  EXPECT_EQ(warnings[1], "s.json: field 'units': unknown key, kept as extra data; did you mean 'unit'?");
  EXPECT_EQ(s.unit, "inch");
  EXPECT_TRUE(s.extra.contains("units"));
}

// Issue 11: a centre of 1e308 mm gave positions of -4.6e17 (an overflowing conversion later on).
TEST(SidecarErrors, LengthsBeyondTheLimitAreErrors) {
  const auto e = from_json_error(R"({"unit": "mm", "feature_center": [1e308, 0]})");
  EXPECT_EQ(e.field(), "feature_center[0]");
  EXPECT_THAT(e.reason(), HasSubstr("beyond the limit of 1e6 inches"));
  EXPECT_NO_THROW(sidecar_from_json(json::parse(R"({"swipe_direction": [1e300, 0]})"), "s.json"));  // a direction
}

// The map holds a MaterialInfo, not the file's struct: the known fields carry over, the rest of the
// sidecar is kept verbatim as provenance, so a map written from it embeds the same sidecar.
TEST(MaterialInfo, ConvertsFromAndBackToASidecarWithoutLoss) {
  const Sidecar a = sidecar_from_json(json::parse(kMmSidecar), "s.json");
  const MaterialInfo m = material_info(a);
  EXPECT_EQ(m.feature, a.feature);
  EXPECT_EQ(m.feature_center, a.feature_center);
  EXPECT_EQ(m.feature_radius, a.feature_radius);
  EXPECT_EQ(m.swipe_direction, a.swipe_direction);
  EXPECT_EQ(m.unit, "mm");
  ASSERT_TRUE(m.hand.has_value());
  EXPECT_EQ(m.hand->sensor_offsets.size(), a.hand->sensor_offsets.size());
  EXPECT_EQ(m.on_feature.discs.size(), a.on_feature.discs.size());
  EXPECT_FALSE(m.provenance.empty());
  EXPECT_EQ(sidecar_to_json(sidecar_of(m)), sidecar_to_json(a));
  // Defaults: no provenance, and back to an empty extra.
  const MaterialInfo d = material_info(Sidecar{});
  EXPECT_TRUE(d.provenance.empty());
  EXPECT_TRUE(sidecar_of(d).extra.empty());
  MaterialInfo bad;
  bad.provenance = "[1, 2]";
  EXPECT_THROW(sidecar_of(bad), ConfigError);
}

}  // namespace
}  // namespace hapticloc
