#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <sstream>

#include "hapticloc/core/error.hpp"
#include "hapticloc/io/log_reader.hpp"

namespace hapticloc {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

std::vector<LogRow> read_all(const std::string& text, LogReaderOptions o = {}) {
  std::istringstream in(text);
  LogReader r(in, "test.csv", std::move(o));
  std::vector<LogRow> rows;
  LogRow row;
  while (r.next(row)) rows.push_back(row);
  return rows;
}

// Runs `f` and returns the InputError it throws (fails the test if none).
InputError error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "expected an InputError";
  return InputError("", 0, "", "none");
}

InputError read_error(const std::string& text, LogReaderOptions o = {}) {
  return error_of([&] { read_all(text, o); });
}

const std::string kHeader = "scan,swipe,t,hand_x,hand_y,x,y,prop.a,tact.s.0\n";

TEST(SplitCsvLine, Rfc4180Quoting) {
  std::vector<std::string> f;
  ASSERT_TRUE(split_csv_line(R"(a,"b,c","say ""hi""",,"")", f));
  EXPECT_THAT(f, ElementsAre("a", "b,c", "say \"hi\"", "", ""));
  ASSERT_TRUE(split_csv_line("", f));
  EXPECT_THAT(f, ElementsAre(""));
  ASSERT_TRUE(split_csv_line("1,2,", f));  // fields reused across calls, count follows the line
  EXPECT_THAT(f, ElementsAre("1", "2", ""));
  EXPECT_FALSE(split_csv_line(R"(1,"open)", f));
  EXPECT_EQ(f.size(), 2u);  // the open field is the last one
}

TEST(LogReader, ReadsRowsInFileOrderAndScalesLengths) {
  LogReaderOptions o;
  o.inches_per_unit = 0.5;
  const auto rows = read_all(kHeader + "1,2,0.25,10,20,2,4,0.5,7\n1,2,0.5,12,20,4,4,-1e-3,8\n", o);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].scan, 1);
  EXPECT_EQ(rows[0].swipe, 2);
  EXPECT_EQ(rows[0].t, 0.25);
  EXPECT_EQ(rows[0].hand, (Point2{5.0, 10.0}));
  ASSERT_TRUE(rows[0].state.has_value());
  EXPECT_EQ(*rows[0].state, (Point2{1.0, 2.0}));
  EXPECT_THAT(std::vector<double>(rows[1].z.begin(), rows[1].z.end()), ElementsAre(-1e-3, 8.0));  // as-is
  EXPECT_EQ(rows[0].line, 2u);
  EXPECT_EQ(rows[1].line, 3u);
}

TEST(LogReader, AnyColumnOrderAndExtraColumnsIgnored) {
  std::istringstream in("tact.s.0,comment,y,hand_y,t,prop.a,x,swipe,hand_x,scan,notes\n"
                        "7,hello,4,20,0.25,0.5,2,2,10,1,\n");
  LogReader r(in, "test.csv");
  EXPECT_THAT(r.channels().names(), ElementsAre("tact.s.0", "prop.a"));  // file order
  LogRow row;
  ASSERT_TRUE(r.next(row));
  EXPECT_EQ(row.scan, 1);
  EXPECT_EQ(row.swipe, 2);
  EXPECT_EQ(row.t, 0.25);
  EXPECT_EQ(row.hand, (Point2{10.0, 20.0}));
  EXPECT_EQ(*row.state, (Point2{2.0, 4.0}));
  EXPECT_EQ(row.z[0], 7.0);
  EXPECT_EQ(row.z[1], 0.5);
  EXPECT_FALSE(r.next(row));
}

TEST(LogReader, ExpectedLayoutReordersAndIgnoresOtherChannels) {
  LogReaderOptions o;
  o.expected = ChannelLayout({"tact.s.0", "prop.a"});
  const auto rows = read_all("scan,swipe,t,hand_x,hand_y,prop.a,prop.unused,tact.s.0\n0,0,0,0,0,1,2,3\n", o);
  ASSERT_EQ(rows.size(), 1u);
  ASSERT_EQ(rows[0].z.size(), 2);
  EXPECT_EQ(rows[0].z[0], 3.0);
  EXPECT_EQ(rows[0].z[1], 1.0);
  EXPECT_FALSE(rows[0].state.has_value());
}

TEST(LogReader, QuotedHeaderAndFieldsCrlfBomAndBlankLines) {
  const std::string text =
      "\xEF\xBB\xBF\"scan\",\"swipe\",t,\"hand_x\",hand_y,\"prop.a\",\"a note, with comma\"\r\n"
      "\"3\",4,\" 0.5 \",1,2,\"-7.25\",\"x,\"\"y\"\"\"\r\n"
      "\r\n"
      "3,4,1.5,1,2,+8,z\r\n";
  const auto rows = read_all(text);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].scan, 3);
  EXPECT_EQ(rows[0].t, 0.5);
  EXPECT_EQ(rows[0].z[0], -7.25);
  EXPECT_EQ(rows[1].z[0], 8.0);
  EXPECT_EQ(rows[1].line, 4u);
}

TEST(LogReader, StreamsRowByRowWithoutReadingAhead) {
  // A live log: each row must be available as soon as its line is in the stream.
  std::stringstream pipe;
  pipe << "scan,swipe,t,hand_x,hand_y,prop.a\n";
  LogReader r(pipe, "-");
  LogRow row;
  for (int i = 0; i < 3; ++i) {
    pipe.clear();
    pipe << "0,0," << i << ",0,0," << 10 * i << "\n";
    ASSERT_TRUE(r.next(row));
    EXPECT_EQ(row.t, i);
    EXPECT_EQ(row.z[0], 10.0 * i);
    EXPECT_EQ(row.line, static_cast<std::size_t>(i + 2));
    pipe.clear();
    EXPECT_FALSE(r.next(row));  // nothing more yet
  }
  EXPECT_EQ(r.source(), "-");
  EXPECT_FALSE(r.has_state_columns());
}

TEST(LogReader, IntegralDecimalsAreIntegers) {
  const auto rows = read_all("scan,swipe,t,hand_x,hand_y\n2.0,-3,0,0,0\n");
  EXPECT_EQ(rows[0].scan, 2);
  EXPECT_EQ(rows[0].swipe, -3);
}

TEST(LogReader, NonFiniteMeasurementsAllowedOnRequest) {
  LogReaderOptions o;
  o.allow_nonfinite_measurements = true;
  const auto rows = read_all("scan,swipe,t,hand_x,hand_y,prop.a,prop.b\n0,0,0,0,0,nan,1\n0,0,1,0,0,2,inf\n0,0,2,0,0,,3\n", o);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_TRUE(std::isnan(rows[0].z[0]));
  EXPECT_EQ(rows[0].z[1], 1.0);
  EXPECT_TRUE(std::isnan(rows[1].z[1]));
  EXPECT_TRUE(std::isnan(rows[2].z[0]));  // an empty reading is missing too
  // Still required to be numbers, and required columns stay strict.
  EXPECT_EQ(read_error("scan,swipe,t,hand_x,hand_y,prop.a\n0,0,0,0,0,abc\n", o).field(), "prop.a");
  EXPECT_EQ(read_error("scan,swipe,t,hand_x,hand_y,prop.a\n0,0,nan,0,0,1\n", o).field(), "t");
}

// ---- one test per class of bad input, each asserting file, line and field ----

TEST(LogReaderErrors, EmptyFile) {
  for (const std::string text : {"", "\n\n  \n"}) {
    const auto e = read_error(text);
    EXPECT_EQ(e.file(), "test.csv");
    EXPECT_THAT(e.reason(), HasSubstr("empty file"));
  }
}

TEST(LogReaderErrors, MissingRequiredColumnIsNamed) {
  const auto e = read_error("scan,swipe,hand_x,hand_y,prop.a\n0,0,0,0,1\n");
  EXPECT_EQ(e.line(), 1u);
  EXPECT_EQ(e.field(), "t");
  EXPECT_STREQ(e.what(), "test.csv:1: field 't': missing required column");
  const auto both = read_error("scan,swipe,prop.a\n");
  EXPECT_EQ(both.field(), "t");
  EXPECT_THAT(both.reason(), HasSubstr("'hand_x' 'hand_y'"));
}

TEST(LogReaderErrors, StateColumnsOnlyWhenRequired) {
  const std::string text = "scan,swipe,t,hand_x,hand_y,prop.a\n0,0,0,0,0,1\n";
  EXPECT_EQ(read_all(text).size(), 1u);
  LogReaderOptions o;
  o.require_state = true;
  const auto e = read_error(text, o);
  EXPECT_EQ(e.line(), 1u);
  EXPECT_EQ(e.field(), "x");
  EXPECT_THAT(e.reason(), HasSubstr("'y'"));
  const auto half = read_error("scan,swipe,t,hand_x,hand_y,x,prop.a\n");
  EXPECT_EQ(half.field(), "y");
}

TEST(LogReaderErrors, DuplicatedColumn) {
  const auto e = read_error("scan,swipe,t,hand_x,hand_y,prop.a,prop.a\n");
  EXPECT_EQ(e.line(), 1u);
  EXPECT_EQ(e.field(), "prop.a");
  EXPECT_THAT(e.reason(), HasSubstr("duplicated column (columns 6 and 7)"));
  EXPECT_EQ(read_error("t,scan,swipe,t,hand_x,hand_y\n").field(), "t");
  // Duplicated unknown columns are ignored like any unknown column.
  EXPECT_EQ(read_all("scan,swipe,t,hand_x,hand_y,note,note\n0,0,0,0,0,a,b\n").size(), 1u);
}

TEST(LogReaderErrors, NonNumericField) {
  std::string text = "scan,swipe,t,hand_x,hand_y,prop.d_index_thumb\n";
  for (int i = 0; i < 15; ++i) text += "0,0," + std::to_string(i) + ",0,0,1\n";
  text += "0,0,16,0,0,abc\n";  // line 17
  const auto e = read_error(text);
  EXPECT_STREQ(e.what(), "test.csv:17: field 'prop.d_index_thumb': expected a number, got 'abc'");
  EXPECT_EQ(read_error(kHeader + "0,0,0,1.5.2,0,0,0,0,0\n").field(), "hand_x");
  EXPECT_EQ(read_error(kHeader + "0,0,0,0,0,0,0,1,2x\n").field(), "tact.s.0");  // whole field must parse
  EXPECT_THAT(read_error(kHeader + "0,0,,0,0,0,0,1,2\n").reason(), HasSubstr("empty field"));
  EXPECT_EQ(read_error(kHeader + "0,0,0,0,0,0,0,1,1e999\n").field(), "tact.s.0");
  LogReaderOptions metres;
  metres.inches_per_unit = 1.0 / 0.0254;
  EXPECT_EQ(read_error(kHeader + "0,0,0,0,1e308,0,0,1,2\n", metres).field(), "hand_y");  // overflows to inf
}

TEST(LogReaderErrors, NonFiniteValues) {
  for (const std::string bad : {"nan", "NaN", "inf", "-inf", "infinity"}) {
    const auto req = read_error(kHeader + "0,0,0,0,0," + bad + ",0,1,2\n");
    EXPECT_EQ(req.line(), 2u);
    EXPECT_EQ(req.field(), "x");
    EXPECT_THAT(req.reason(), HasSubstr("expected a finite number"));
    const auto meas = read_error(kHeader + "0,0,0,0,0,0,0," + bad + ",2\n");
    EXPECT_EQ(meas.field(), "prop.a");
  }
}

TEST(LogReaderErrors, RaggedRow) {
  const auto e = read_error(kHeader + "0,0,0,0,0,0,0,1,2\n0,0,0,0,0,0,0,1\n");
  EXPECT_EQ(e.line(), 3u);
  EXPECT_THAT(e.reason(), HasSubstr("expected 9 fields, got 8"));
  EXPECT_THAT(read_error(kHeader + "0,0,0,0,0,0,0,1,2,3\n").reason(), HasSubstr("expected 9 fields, got 10"));
}

TEST(LogReaderErrors, LineLongerThanOneMiB) {
  const std::string text = kHeader + "0,0,0,0,0,0,0,1,2\n0,0,0,0,0,0,0,1," + std::string(std::size_t{1} << 20, '1') + "\n";
  const auto e = read_error(text);
  EXPECT_EQ(e.line(), 3u);
  EXPECT_THAT(e.reason(), HasSubstr("longer than 1 MiB"));
}

TEST(LogReaderErrors, UnterminatedQuote) {
  const auto e = read_error(kHeader + "0,0,0,0,0,0,0,\"1,2\n");
  EXPECT_EQ(e.line(), 2u);
  EXPECT_EQ(e.field(), "prop.a");
  EXPECT_THAT(e.reason(), HasSubstr("unterminated quote"));
  EXPECT_EQ(read_error("scan,\"swipe,t\n").line(), 1u);
}

TEST(LogReaderErrors, ScanAndSwipeMustBeIntegers) {
  const auto e = read_error(kHeader + "0,1.5,0,0,0,0,0,1,2\n");
  EXPECT_EQ(e.line(), 2u);
  EXPECT_EQ(e.field(), "swipe");
  EXPECT_THAT(e.reason(), HasSubstr("expected an integer, got '1.5'"));
  EXPECT_EQ(read_error(kHeader + "a,1,0,0,0,0,0,1,2\n").field(), "scan");
}

TEST(LogReaderErrors, ChannelsMissingFromExpectedLayoutAreAllNamed) {
  LogReaderOptions o;
  o.expected = ChannelLayout({"prop.a", "prop.b", "tact.s.0", "tact.s.1"});
  const auto e = read_error(kHeader, o);
  EXPECT_EQ(e.line(), 1u);
  EXPECT_EQ(e.field(), "prop.b");
  EXPECT_THAT(e.reason(), HasSubstr("2 of 4 missing: prop.b tact.s.1"));
}

TEST(LogReaderErrors, TruncatedFinalLineAfterEarlierRowsWereReturned) {
  std::istringstream in(kHeader + "0,0,0,0,0,0,0,1,2\n0,0,1,0,0,0,0,1");
  LogReader r(in, "test.csv");
  LogRow row;
  ASSERT_TRUE(r.next(row));
  EXPECT_EQ(row.z[1], 2.0);
  try {
    r.next(row);
    FAIL() << "expected InputError";
  } catch (const TruncatedLineError& e) {  // its own type: callers never match message text (issue 9)
    EXPECT_EQ(e.line(), 3u);
    EXPECT_THAT(e.reason(), HasSubstr("truncated line"));
    EXPECT_THAT(e.reason(), HasSubstr("expected 9 fields, got 8"));
  }
  EXPECT_FALSE(r.next(row));  // and the caller can stop there
  // A complete final line without newline is fine.
  EXPECT_EQ(read_all(kHeader + "0,0,0,0,0,0,0,1,2").size(), 1u);
}

// Issue 11: "0.5"7 read as 0.57; anything but blanks after a closing quote is an error.
TEST(SplitCsvLine, TextAfterAClosingQuoteIsAnError) {
  std::vector<std::string> f;
  std::string problem;
  EXPECT_FALSE(split_csv_line(R"(1,"0.5"7,2)", f, &problem));
  EXPECT_EQ(problem, "text after the closing quote of a quoted field");
  EXPECT_EQ(f.size(), 2u);  // the offending field is the last
  ASSERT_TRUE(split_csv_line(R"(1,"0.5"  ,2)", f));
  EXPECT_THAT(f, ElementsAre("1", "0.5", "2"));
  const auto e = read_error(kHeader + "0,0,0,0,0,0,0,\"0.5\"7,1\n");
  EXPECT_EQ(e.line(), 2u);
  EXPECT_EQ(e.field(), "prop.a");
  EXPECT_THAT(e.reason(), HasSubstr("text after the closing quote"));
}

// Issue 11: unknown columns that look like a channel or a required column are a warning with the
// probable name; other unknown columns stay silently ignored.
TEST(LogReader, ChannelLikeUnknownColumnsWarnWithTheProbableName) {
  EXPECT_EQ(likely_column("prop_gap"), "prop.gap");
  EXPECT_EQ(likely_column("Prop.gap"), "prop.gap");
  EXPECT_EQ(likely_column("prop-gap"), "prop.gap");
  EXPECT_EQ(likely_column("tact_middle_tip_3"), "tact.middle_tip.3");
  EXPECT_EQ(likely_column("Hand_X"), "hand_x");
  EXPECT_EQ(likely_column("comment"), "");
  EXPECT_EQ(likely_column("properties"), "");
  const ChannelLayout layout({"prop.Gap"});
  EXPECT_EQ(likely_column("prop.gap", &layout), "prop.Gap");

  std::istringstream in("scan,swipe,t,hand_x,hand_y,x,y,prop.a,prop_gap,notes\n0,0,0,0,0,0,0,1,2,hi\n");
  LogReader r(in, "c.csv");
  ASSERT_EQ(r.warnings().size(), 1u);
  EXPECT_EQ(r.warnings()[0], "c.csv:1: field 'prop_gap': unknown column, ignored; did you mean 'prop.gap'?");
  EXPECT_EQ(r.channels().size(), 1u);
}

// Issue 11: a model that reads only prop.* must not require the tact.* channels of the map.
TEST(LogReader, OnlyTheRequiredChannelsOfTheExpectedLayoutMustBePresent) {
  LogReaderOptions o;
  o.expected = ChannelLayout({"prop.a", "tact.s.0", "tact.s.1"});
  o.required = {0};
  const auto rows = read_all("scan,swipe,t,hand_x,hand_y,prop.a\n0,0,0,0,0,7\n", o);
  ASSERT_EQ(rows.size(), 1u);
  ASSERT_EQ(rows[0].z.size(), 3);
  EXPECT_EQ(rows[0].z[0], 7.0);
  EXPECT_EQ(rows[0].z[1], 0.0);  // not read
  o.required = {0, 2};
  const auto e = read_error("scan,swipe,t,hand_x,hand_y,prop.a\n0,0,0,0,0,7\n", o);
  EXPECT_EQ(e.field(), "tact.s.1");
  EXPECT_THAT(e.reason(), HasSubstr("1 of 3 missing"));
}

// Issue 11: coordinates of 1e308 passed train and failed later; scan = 2^63-1 overflowed an id.
TEST(LogReaderErrors, CoordinatesAndIdsBeyondTheLimits) {
  auto e = read_error(kHeader + "0,0,0,0,0,1e308,0,1,2\n");
  EXPECT_EQ(e.field(), "x");
  EXPECT_THAT(e.reason(), HasSubstr("beyond the limit of 1e6 inches"));
  e = read_error(kHeader + "0,0,0,1e300,0,0,0,1,2\n");
  EXPECT_EQ(e.field(), "hand_x");
  e = read_error(kHeader + "9223372036854775807,0,0,0,0,0,0,1,2\n");
  EXPECT_EQ(e.field(), "scan");
  EXPECT_THAT(e.reason(), HasSubstr("id out of range"));
  e = read_error(kHeader + "0,99999999999999999999,0,0,0,0,0,1,2\n");
  EXPECT_EQ(e.field(), "swipe");
  EXPECT_THAT(e.reason(), HasSubstr("id out of range"));
}

}  // namespace
}  // namespace hapticloc
