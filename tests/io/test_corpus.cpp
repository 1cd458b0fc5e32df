#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <sstream>

#include "hapticloc/core/error.hpp"
#include "hapticloc/io/corpus.hpp"
#include "support/test_support.hpp"

namespace hapticloc {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using testing::read_text;
using testing::TempDir;
using testing::write_text;

// A small hand-built corpus with awkward doubles, so a lossy writer would show.
Corpus make_corpus(std::size_t n, bool with_state = true) {
  Corpus c;
  c.source = "hand-built";
  c.channels = ChannelLayout({"prop.d_index_middle", "prop.d_index_thumb", "tact.middle_tip.0", "tact.middle_tip.1"});
  Rng rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    LogRow r;
    r.scan = static_cast<long>(i / 50);
    r.swipe = static_cast<long>(i / 10 % 5);
    r.t = 0.1 * static_cast<double>(i % 10) + 1e-17;
    r.hand = {g(rng), 1.0 / 3.0 + g(rng)};
    // Tiny and large (within the 1e6 in coordinate limit) values: every digit must survive.
    if (with_state) r.state = Point2{std::ldexp(g(rng), -30), 1e5 * g(rng)};
    r.z = Measurement(4);
    r.z << g(rng), 5e-324 * static_cast<double>(i % 3), -0.0, std::nextafter(1.0, 2.0);
    r.line = i + 2;
    c.append(r);
  }
  c.sidecar.feature = "bump";
  c.sidecar.feature_center = Point2{0.5, -0.25};
  c.sidecar.feature_radius = 0.5;
  return c;
}

template <class A, class B>
bool bit_equal(const A& a, const B& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  for (Eigen::Index i = 0; i < a.size(); ++i)
    if (std::memcmp(a.data() + i, b.data() + i, sizeof(double)) != 0) return false;
  return true;
}

InputError read_error(const std::string& path, CorpusReadOptions o = {}) {
  try {
    read_corpus(path, std::move(o));
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "expected an InputError";
  return InputError("", 0, "", "none");
}

TEST(Corpus, AppendAndRow) {
  const Corpus c = make_corpus(12);
  EXPECT_EQ(c.size(), 12u);
  EXPECT_TRUE(c.has_state());
  EXPECT_EQ(c.z.rows(), 12);
  const LogRow r = c.row(11);
  EXPECT_EQ(r.scan, 0);
  EXPECT_EQ(r.swipe, 1);
  EXPECT_EQ(r.line, 13u);
  EXPECT_EQ(r.z[3], c.z(11, 3));
  EXPECT_EQ(*r.state, (Point2{c.state(11, 0), c.state(11, 1)}));

  Corpus bad = make_corpus(1);
  LogRow wrong = bad.row(0);
  wrong.z = Measurement(3);
  EXPECT_THROW(bad.append(wrong), ConfigError);
  wrong = bad.row(0);
  wrong.state.reset();
  EXPECT_THROW(bad.append(wrong), ConfigError);  // no mixing with and without state
  EXPECT_THROW(bad.append(std::vector<LogRow>{bad.row(0), wrong}), ConfigError);
  EXPECT_EQ(bad.size(), 1u);  // a rejected batch changes nothing
  bad.append(std::vector<LogRow>{bad.row(0), bad.row(0)});
  EXPECT_EQ(bad.size(), 3u);
  EXPECT_EQ(bad.z.rows(), 3);
  EXPECT_EQ(bad.state.rows(), 3);
}

TEST(Corpus, RoundTripIsBitExact) {
  TempDir dir;
  const std::string path = dir.file("corpus.csv");
  const Corpus c = make_corpus(200);
  write_corpus(path, c);
  const std::string text = read_text(path);
  EXPECT_EQ(text.substr(0, text.find('\n') + 1),
            "scan,swipe,t,hand_x,hand_y,x,y,prop.d_index_middle,prop.d_index_thumb,tact.middle_tip.0,tact.middle_tip.1\n");
  CorpusReadOptions o;
  o.require_state = true;
  const Corpus back = read_corpus(path, o);
  EXPECT_EQ(back.source, path);
  EXPECT_EQ(back.channels, c.channels);
  EXPECT_EQ(back.scan, c.scan);
  EXPECT_EQ(back.swipe, c.swipe);
  EXPECT_EQ(back.t, c.t);
  EXPECT_TRUE(bit_equal(back.hand, c.hand));
  EXPECT_TRUE(bit_equal(back.state, c.state));
  EXPECT_TRUE(bit_equal(back.z, c.z));  // including -0.0 and denormals
  EXPECT_EQ(back.line.front(), 2u);
  EXPECT_EQ(back.line.back(), 201u);
  EXPECT_EQ(back.sidecar.feature, "bump");
  EXPECT_EQ(back.sidecar.feature_center, (Point2{0.5, -0.25}));
  EXPECT_EQ(back.sidecar.unit, "inch");
  // No temporary files are left beside the outputs.
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) files.push_back(e.path().filename().string());
  std::sort(files.begin(), files.end());
  EXPECT_THAT(files, ElementsAre("corpus.csv", "corpus.csv.json"));
}

TEST(Corpus, LogWithoutStateRoundTrips) {
  TempDir dir;
  const std::string path = dir.file("log.csv");
  write_corpus(path, make_corpus(5, false));
  EXPECT_EQ(read_text(path).rfind("scan,swipe,t,hand_x,hand_y,prop.", 0), 0u);
  const Corpus back = read_corpus(path);
  EXPECT_FALSE(back.has_state());
  EXPECT_EQ(back.state.rows(), 0);
  EXPECT_EQ(back.size(), 5u);
  CorpusReadOptions o;
  o.require_state = true;
  EXPECT_EQ(read_error(path, o).field(), "x");
}

TEST(Corpus, ChannelNamesNeedingQuotesRoundTrip) {
  TempDir dir;
  const std::string path = dir.file("q.csv");
  Corpus c;
  c.channels = ChannelLayout({"prop.a,b", "tact.\"s\".0"});
  LogRow r;
  r.z = Measurement(2);
  r.z << 1.0, 2.0;
  c.append(r);
  write_corpus(path, c);
  EXPECT_EQ(read_corpus(path).channels, c.channels);
  // A channel the reader would ignore is refused rather than silently lost.
  Corpus other;
  other.channels = ChannelLayout({"pressure"});
  EXPECT_THROW(write_corpus(dir.file("lost.csv"), other), ConfigError);
  EXPECT_FALSE(std::filesystem::exists(dir.file("lost.csv")));
}

TEST(Corpus, SidecarUnitConvertsCsvLengthsButNotMeasurements) {
  TempDir dir;
  const std::string path = dir.file("mm.csv");
  write_text(path, "scan,swipe,t,hand_x,hand_y,x,y,prop.a\n0,0,0.5,25.4,-50.8,254,0,25.4\n");
  write_text(path + ".json", R"({"unit": "mm", "feature_radius": 12.7})");
  const Corpus c = read_corpus(path);
  EXPECT_EQ(c.sidecar.unit, "mm");
  EXPECT_DOUBLE_EQ(c.hand(0, 0), 1.0);
  EXPECT_DOUBLE_EQ(c.hand(0, 1), -2.0);
  EXPECT_DOUBLE_EQ(c.state(0, 0), 10.0);
  EXPECT_DOUBLE_EQ(*c.sidecar.feature_radius, 0.5);
  EXPECT_EQ(c.z(0, 0), 25.4);  // measurement channels as-is
  EXPECT_EQ(c.t[0], 0.5);
  // Written back in inches with unit "inch", it reads back to the same numbers.
  const std::string out = dir.file("inch.csv");
  write_corpus(out, c);
  const Corpus again = read_corpus(out);
  EXPECT_EQ(again.sidecar.unit, "inch");
  EXPECT_TRUE(bit_equal(again.hand, c.hand));
  EXPECT_EQ(*again.sidecar.feature_radius, *c.sidecar.feature_radius);
}

TEST(Corpus, ReadsFromAStream) {
  std::istringstream in("scan,swipe,t,hand_x,hand_y,prop.a\n0,0,0,1,2,3\n");
  Sidecar s;
  s.unit = "cm";
  const Corpus c = read_corpus(in, "-", {}, s);
  EXPECT_EQ(c.source, "-");
  EXPECT_DOUBLE_EQ(c.hand(0, 1), 2.0 / 2.54);
}

TEST(CorpusErrors, HeaderOnly) {
  TempDir dir;
  const std::string path = dir.file("h.csv");
  write_text(path, "scan,swipe,t,hand_x,hand_y,x,y,prop.a\n");
  const auto e = read_error(path);
  EXPECT_EQ(e.file(), path);
  EXPECT_THAT(e.reason(), HasSubstr("no data rows"));
}

TEST(CorpusErrors, EmptyMissingAndDirectory) {
  TempDir dir;
  const std::string path = dir.file("e.csv");
  write_text(path, "");
  EXPECT_THAT(read_error(path).reason(), HasSubstr("empty file"));
  EXPECT_EQ(read_error(path).file(), path);
  EXPECT_THAT(read_error(dir.file("nope.csv")).reason(), HasSubstr("cannot open"));
  EXPECT_THAT(read_error(dir.path().string()).reason(), HasSubstr("directory"));
}

TEST(CorpusErrors, BadSidecarNamesTheSidecarFile) {
  TempDir dir;
  const std::string path = dir.file("c.csv");
  write_text(path, "scan,swipe,t,hand_x,hand_y,prop.a\n0,0,0,0,0,1\n");
  write_text(path + ".json", R"({"unit": "furlong"})");
  const auto e = read_error(path);
  EXPECT_EQ(e.file(), path + ".json");
  EXPECT_EQ(e.field(), "unit");
}

TEST(CorpusErrors, ExpectedLayoutChecked) {
  TempDir dir;
  const std::string path = dir.file("c.csv");
  write_text(path, "scan,swipe,t,hand_x,hand_y,prop.a\n0,0,0,0,0,1\n");
  CorpusReadOptions o;
  o.expected = ChannelLayout({"prop.a", "tact.s.0"});
  const auto e = read_error(path, o);
  EXPECT_EQ(e.line(), 1u);
  EXPECT_EQ(e.field(), "tact.s.0");
}

TEST(Corpus, LargeCorpusRoundTripsBitExactly) {
  // 25k rows x 19 channels, the size of the paper's training scans (bench_io measures the read time).
  TempDir dir;
  const std::string path = dir.file("big.csv");
  Corpus c;
  std::vector<std::string> names;
  for (int k = 0; k < 19; ++k) names.push_back("tact.s." + std::to_string(k));
  c.channels = ChannelLayout(names);
  std::vector<LogRow> rows(25000);
  for (int i = 0; i < 25000; ++i) {
    LogRow& r = rows[static_cast<std::size_t>(i)];
    r.t = 0.01 * i;
    r.state = Point2{1e-4 * i, 0.0};
    r.z = Measurement::Zero(19);
    r.z[3] = std::sqrt(static_cast<double>(i));
  }
  c.append(rows);
  write_corpus(path, c);
  const Corpus back = read_corpus(path);
  EXPECT_EQ(back.size(), 25000u);
  EXPECT_TRUE(bit_equal(back.z, c.z));
}

}  // namespace
}  // namespace hapticloc
