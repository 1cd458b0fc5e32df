#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>

#include "hapticloc/core/error.hpp"
#include "hapticloc/io/sidecar.hpp"
#include "hapticloc/map/map_file.hpp"
#include "support/test_support.hpp"

namespace hapticloc {
namespace {

using ::testing::HasSubstr;
using testing::read_text;
using testing::TempDir;
using testing::write_text;

Corpus make_corpus(int n, int m) {
  Corpus c;
  c.source = "train.csv";
  std::vector<std::string> names{"prop.d_index_thumb"};
  for (int k = 1; k < m; ++k) names.push_back("tact.middle_tip." + std::to_string(k - 1));
  c.channels = ChannelLayout(names);
  Rng rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<LogRow> rows(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    LogRow& r = rows[static_cast<std::size_t>(i)];
    r.scan = i / 100;
    r.swipe = i / 10 % 10;
    r.state = Point2{u(rng), 0.5 * u(rng)};
    r.z = Measurement(m);
    for (int k = 0; k < m; ++k) r.z[k] = u(rng) / 3.0;
  }
  c.append(rows);
  c.sidecar.unit = "inch";
  c.sidecar.feature = "bump";
  c.sidecar.feature_center = Point2{0.0, 0.0};
  c.sidecar.on_feature.discs.push_back({{0.0, 0.0}, 0.75});
  c.sidecar.extra["seed"] = 11;
  return c;
}

InputError load_error(const std::string& path) {
  try {
    load_map(path);
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "expected an InputError";
  return InputError("", 0, "", "none");
}

void expect_same(const HapticMap& a, const HapticMap& b) {
  EXPECT_EQ(a.size(), b.size());
  EXPECT_EQ(a.states(), b.states());  // exact: doubles are stored as their bits
  EXPECT_EQ(a.measurements(), b.measurements());
  EXPECT_EQ(a.channels(), b.channels());
  EXPECT_EQ(a.swipe_ids(), b.swipe_ids());
  EXPECT_EQ(a.config().k, b.config().k);
  EXPECT_EQ(a.source(), b.source());
  EXPECT_EQ(sidecar_to_json(sidecar_of(a.meta())), sidecar_to_json(sidecar_of(b.meta())));
  EXPECT_EQ(a.channel_std(), b.channel_std());
  EXPECT_EQ(a.index().size(), b.index().size());
}

struct MapFileTest : ::testing::Test {
  TempDir dir;
  std::string path = dir.file("m.hmap");
  std::shared_ptr<const HapticMap> map = HapticMap::build(make_corpus(300, 5), MapConfig{12});
  void SetUp() override { save_map(*map, path); }
  std::string bytes() const { return read_text(path); }
  void rewrite(const std::string& b) const { write_text(path, b); }
};

// Issue 11: the map records the unit its corpus was in (the default unit of logs read against it),
// and swipe ids are dense, so scan = 2^63-1 cannot overflow an id (it did: scan * 100000).
TEST(MapFile, StoresTheCorpusUnitAndDenseSwipeIds) {
  TempDir dir;
  Corpus c = make_corpus(40, 3);
  c.sidecar.unit = "mm";
  for (auto& s : c.scan) s = s == 0 ? std::numeric_limits<long>::max() : s;
  const auto map = HapticMap::build(c, MapConfig{5});
  EXPECT_EQ(map->swipe_ids().front(), 0);
  EXPECT_EQ(map->swipe_ids().back(), 3);  // 4 (scan, swipe) pairs
  save_map(*map, dir.file("m.hlmap"));
  const auto back = load_map(dir.file("m.hlmap"));
  EXPECT_EQ(back->meta().unit, "mm");
  EXPECT_EQ(back->swipe_ids(), map->swipe_ids());
  EXPECT_EQ(back->meta().feature_center, map->meta().feature_center);  // lengths stay in inches
}

// Issue 10: format version 2 stores the fitted parameters; a map without them stores none.
TEST(MapFile, FittedParametersRoundTrip) {
  TempDir dir;
  MapConfig cfg{5};
  FittedParameters f;
  f.folds = "4 folds by scan";
  f.corpus = "train.csv";
  f.values.push_back({"tactile-gmm", "gmm_sigma_x", 1e-4, 0.0075, "held-out log-likelihood", 12.5, -3.25, 9, ""});
  f.values.push_back({"tactile", "k", 12, 30, "held-out log-likelihood", 4.0, std::nan(""), 8, ""});
  cfg.fitted = f;
  const auto map = HapticMap::build(make_corpus(40, 3), cfg);
  save_map(*map, dir.file("f.hlmap"));
  const auto back = load_map(dir.file("f.hlmap"));
  ASSERT_TRUE(back->config().fitted.has_value());
  EXPECT_EQ(back->config().fitted->folds, "4 folds by scan");
  const auto* sx = back->config().fitted->find("tactile-gmm", "gmm_sigma_x");
  ASSERT_NE(sx, nullptr);
  EXPECT_EQ(sx->value, 1e-4);
  EXPECT_EQ(sx->default_value, 0.0075);
  EXPECT_EQ(sx->score, 12.5);
  EXPECT_EQ(sx->candidates, 9u);
  EXPECT_TRUE(std::isnan(back->config().fitted->find("tactile", "k")->default_score));
  EXPECT_EQ(back->config().fitted->find("tactile", "gmm_sigma_x"), nullptr);

  save_map(*HapticMap::build(make_corpus(40, 3), MapConfig{5}), dir.file("p.hlmap"));
  EXPECT_FALSE(load_map(dir.file("p.hlmap"))->config().fitted.has_value());
}

// Format version 3: a value may name its sensor group; version 2 files (the same layout, values
// without a group) still load, their values model-wide.
TEST(MapFile, GroupValuesRoundTripAndVersion2StillLoads) {
  TempDir dir;
  MapConfig cfg{5};
  FittedParameters f;
  f.folds = "4 folds by scan";
  f.corpus = "train.csv";
  f.values.push_back({"proprio+tactile", "k", 8, 30, "held-out log-likelihood", 1.5, 1.0, 9, "prop"});
  f.values.push_back({"proprio+tactile", "k", 45, 30, "held-out log-likelihood", 2.5, 2.0, 9, "tact.s"});
  f.values.push_back({"tactile", "k", 12, 30, "held-out log-likelihood", 4.0, 3.0, 8, ""});
  cfg.fitted = f;
  save_map(*HapticMap::build(make_corpus(40, 3), cfg), dir.file("g.hlmap"));
  const auto back = load_map(dir.file("g.hlmap"));
  const auto& fb = *back->config().fitted;
  ASSERT_NE(fb.find("proprio+tactile", "k", "prop"), nullptr);
  EXPECT_EQ(fb.find("proprio+tactile", "k", "prop")->value, 8);
  EXPECT_EQ(fb.find("proprio+tactile", "k", "tact.s")->value, 45);
  EXPECT_EQ(fb.find("proprio+tactile", "k"), nullptr);
  EXPECT_EQ(fb.find("tactile", "k")->value, 12);

  // The same file stamped version 2 (as `fit` wrote before groups): loads, values model-wide.
  MapConfig c2{5};
  FittedParameters f2 = f;
  f2.values.resize(1);
  f2.values[0].group.clear();
  c2.fitted = f2;
  save_map(*HapticMap::build(make_corpus(40, 3), c2), dir.file("v2.hlmap"));
  std::string b;
  {
    std::ifstream in(dir.file("v2.hlmap"), std::ios::binary);
    b.assign(std::istreambuf_iterator<char>(in), {});
  }
  b[8] = 2;  // the checksum covers the payload only
  {
    std::ofstream out(dir.file("v2.hlmap"), std::ios::binary | std::ios::trunc);
    out << b;
  }
  const auto v2 = load_map(dir.file("v2.hlmap"));
  ASSERT_TRUE(v2->config().fitted.has_value());
  EXPECT_EQ(v2->config().fitted->find("proprio+tactile", "k")->value, 8);
}

TEST(Fnv1a64, KnownVectors) {
  EXPECT_EQ(fnv1a64("", 0), 0xcbf29ce484222325ULL);
  EXPECT_EQ(fnv1a64("a", 1), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(fnv1a64("foobar", 6), 0x85944171f73967e8ULL);
}

TEST_F(MapFileTest, RoundTrip) {
  const auto back = load_map(path);
  expect_same(*map, *back);
  EXPECT_EQ(back->meta().feature, "bump");
  EXPECT_EQ(sidecar_of(back->meta()).extra["seed"], 11);
  EXPECT_TRUE(back->meta().on_feature.contains({0.5, 0.0}));
  // The rebuilt index answers like the original.
  std::vector<std::uint32_t> ia, ib;
  std::vector<double> da, db;
  map->index().knn({0.1, 0.2}, 12, ia, da);
  back->index().knn({0.1, 0.2}, 12, ib, db);
  EXPECT_EQ(ia, ib);
  EXPECT_EQ(da, db);
  // Only the map itself in the directory: no temporary left by the atomic write.
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), {}), 1);
}

TEST_F(MapFileTest, LayoutOfTheHeader) {
  const std::string b = bytes();
  ASSERT_GE(b.size(), 28u);
  EXPECT_EQ(std::memcmp(b.data(), "HAPTMAP\0", 8), 0);
  EXPECT_EQ(static_cast<unsigned char>(b[8]), kMapFormatVersion);  // little-endian u32
  EXPECT_EQ(b[9], 0);
  std::uint64_t payload = 0;
  for (int i = 7; i >= 0; --i) payload = payload << 8 | static_cast<unsigned char>(b[12 + i]);
  EXPECT_EQ(payload + 28, b.size());
  std::uint64_t sum = 0;
  for (int i = 7; i >= 0; --i) sum = sum << 8 | static_cast<unsigned char>(b[20 + payload + i]);
  EXPECT_EQ(sum, fnv1a64(b.data() + 20, payload));
}

TEST_F(MapFileTest, TruncatedAtSeveralLengths) {
  const std::string b = bytes();
  for (const std::size_t len : {std::size_t{4}, std::size_t{8}, std::size_t{11}, std::size_t{20}, std::size_t{27},
                                std::size_t{100}, b.size() / 2, b.size() - 8, b.size() - 1}) {
    rewrite(b.substr(0, len));
    const auto e = load_error(path);
    EXPECT_EQ(e.file(), path) << len;
    EXPECT_THAT(e.reason(), HasSubstr("truncated")) << len;
    EXPECT_THAT(e.reason(), HasSubstr("got " + std::to_string(len))) << len;
  }
}

TEST_F(MapFileTest, FlippedBitInPayloadIsCorrupt) {
  const std::string b = bytes();
  for (const std::size_t at : {std::size_t{20}, std::size_t{64}, b.size() / 2, b.size() - 9}) {
    std::string c = b;
    c[at] = static_cast<char>(c[at] ^ 0x10);
    rewrite(c);
    EXPECT_EQ(load_error(path).reason(), "corrupt (checksum mismatch)") << at;
  }
  std::string c = b;
  c.back() = static_cast<char>(c.back() ^ 1);  // in the checksum itself
  rewrite(c);
  EXPECT_EQ(load_error(path).reason(), "corrupt (checksum mismatch)");
}

TEST_F(MapFileTest, FutureVersionIsRejected) {
  std::string b = bytes();
  b[8] = 4;
  rewrite(b);
  const auto e = load_error(path);
  EXPECT_EQ(e.reason(), "written by a newer hapticloc, format version 4; this build reads <=3");
  EXPECT_STREQ(e.what(), (path + ": written by a newer hapticloc, format version 4; this build reads <=3").c_str());
}

TEST_F(MapFileTest, TrailingBytesAreRejected) {
  rewrite(bytes() + "x");
  EXPECT_THAT(load_error(path).reason(), HasSubstr("trailing"));
}

TEST_F(MapFileTest, ForeignFiles) {
  rewrite("scan,swipe,t,hand_x,hand_y,x,y,prop.a\n0,0,0,0,0,0,0,1\n");
  EXPECT_THAT(load_error(path).reason(), HasSubstr("not a hapticloc map file"));
  EXPECT_THAT(load_error(path).reason(), HasSubstr("text file"));
  rewrite(std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16));
  EXPECT_THAT(load_error(path).reason(), HasSubstr("not a hapticloc map file"));
  rewrite("");
  EXPECT_THAT(load_error(path).reason(), HasSubstr("empty file"));
  EXPECT_THAT(load_error(dir.file("absent.hmap")).reason(), HasSubstr("cannot open"));
}

// Rewrites the payload with a valid checksum, so the checks inside the payload are reached.
std::string with_payload(const std::string& payload) {
  std::string b("HAPTMAP\0", 8);
  auto put = [&](std::uint64_t v, int bytes) {
    for (int i = 0; i < bytes; ++i) b += static_cast<char>(v >> (8 * i) & 0xff);
  };
  put(1, 4);  // the version 1 layout (no fitted parameters): older maps still load
  put(payload.size(), 8);
  b += payload;
  put(fnv1a64(payload.data(), payload.size()), 8);
  return b;
}

std::string u64(std::uint64_t v) {
  std::string s;
  for (int i = 0; i < 8; ++i) s += static_cast<char>(v >> (8 * i) & 0xff);
  return s;
}

TEST_F(MapFileTest, AbsurdSizesInsideThePayloadAreRejectedBeforeAllocating) {
  // k, then a channel count of 2^60.
  rewrite(with_payload(u64(5) + u64(std::uint64_t{1} << 60)));
  EXPECT_THAT(load_error(path).reason(), HasSubstr("channel count"));
  // One channel whose name claims 2^62 bytes.
  rewrite(with_payload(u64(5) + u64(1) + u64(std::uint64_t{1} << 62) + "abc"));
  EXPECT_THAT(load_error(path).reason(), HasSubstr("channel name"));
  // A valid prefix, then a row count far beyond the bytes left.
  const std::string head = u64(1) + u64(1) + u64(6) + "prop.a" + u64(2) + "{}" + u64(1) + "s";
  rewrite(with_payload(head + u64(~std::uint64_t{0}) + std::string(64, '\0')));
  EXPECT_THAT(load_error(path).reason(), HasSubstr("row count"));
  // Row count consistent with nothing: 2 rows announced, 1 row of bytes present.
  rewrite(with_payload(head + u64(2) + std::string(32, '\0')));
  EXPECT_THAT(load_error(path).reason(), HasSubstr("inconsistent"));
}

// A version 1 file (no fitted-parameters field) still loads, without fitted parameters.
TEST_F(MapFileTest, Version1FileLoads) {
  auto str = [](const std::string& t) { return u64(t.size()) + t; };
  auto f64 = [](double v) {
    std::uint64_t b;
    std::memcpy(&b, &v, 8);
    return u64(b);
  };
  const std::string payload = u64(1) + u64(1) + str("prop.a") + str("{}") + str("old.csv") + u64(2) + f64(0.0) + f64(0.0) +
                              f64(1.0) + f64(0.0) + f64(0.5) + f64(0.7) + u64(0) + u64(0);
  rewrite(with_payload(payload));
  const auto m = load_map(path);
  EXPECT_EQ(m->size(), 2u);
  EXPECT_EQ(m->source(), "old.csv");
  EXPECT_EQ(m->measurements()(1, 0), 0.7);
  EXPECT_FALSE(m->config().fitted.has_value());
}

TEST_F(MapFileTest, ValidatesLikeBuild) {
  const std::string head_k = u64(3) + u64(1) + u64(6) + "prop.a" + u64(2) + "{}" + u64(1) + "s";
  // k = 3 > N = 2.
  std::string rows = u64(2);
  for (double v : {0.0, 0.0, 1.0, 0.0, 5.0, 6.0}) {
    std::uint64_t bits;
    std::memcpy(&bits, &v, 8);
    rows += u64(bits);
  }
  rows += u64(0) + u64(0);
  rewrite(with_payload(head_k + rows));
  EXPECT_THAT(load_error(path).reason(), HasSubstr("k = 3"));
  // Duplicate channel names.
  rewrite(with_payload(u64(1) + u64(2) + u64(6) + "prop.a" + u64(6) + "prop.a" + u64(2) + "{}" + u64(1) + "s" + u64(0)));
  EXPECT_THAT(load_error(path).reason(), HasSubstr("duplicate"));
  // Embedded sidecar that is not JSON.
  rewrite(with_payload(u64(1) + u64(1) + u64(6) + "prop.a" + u64(2) + "{]" + u64(1) + "s" + u64(0)));
  EXPECT_THAT(load_error(path).reason(), HasSubstr("sidecar"));
  // Issue 11: an embedded sidecar nested 100,000 deep overflowed the stack; and channel names a CSV
  // could never give ("x", empty, a NUL byte) are corrupt.
  const std::string deep = "{\"a\":" + std::string(100000, '[') + std::string(100000, ']') + "}";
  rewrite(with_payload(u64(1) + u64(1) + u64(6) + "prop.a" + u64(deep.size()) + deep + u64(1) + "s" + u64(0)));
  EXPECT_THAT(load_error(path).reason(), HasSubstr("embedded sidecar: JSON nested deeper than 64 levels"));
  for (const std::string& name : {std::string("x"), std::string(), std::string("prop.\0", 6)}) {
    rewrite(with_payload(u64(1) + u64(1) + u64(name.size()) + name + u64(2) + "{}" + u64(1) + "s" + u64(0)));
    EXPECT_THAT(load_error(path).reason(), HasSubstr("is not a prop.* or tact.* channel")) << name;
  }
}

// The paper's size (25k rows x 19 channels) round-trips; its load time is measured by bench_io.
TEST(MapFile, FullSizeMapRoundTrips) {
  TempDir dir;
  const std::string path = dir.file("big.hmap");
  const auto map = HapticMap::build(make_corpus(25000, 19), MapConfig{30});
  save_map(*map, path);
  const auto back = load_map(path);
  EXPECT_EQ(back->size(), 25000u);
  EXPECT_EQ(back->measurements(), map->measurements());
  EXPECT_EQ(back->states(), map->states());
}

}  // namespace
}  // namespace hapticloc
