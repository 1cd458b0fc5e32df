#pragma once
// CSV reader for corpora and logs (docs/data-format.md). Reads row by row from any stream, so a log
// can be piped in live from a robot. Columns come in any order; unknown columns are ignored, with a
// warning (warnings()) when one looks like a misspelt channel or required column ("prop_gap").
// Every problem throws InputError with the file, 1-based line and column name.
#include <istream>
#include <optional>
#include <string>
#include <vector>

#include "hapticloc/core/channels.hpp"
#include "hapticloc/core/types.hpp"

namespace hapticloc {

struct LogRow {
  long scan = 0;
  long swipe = 0;
  double t = 0.0;                 ///< seconds
  Point2 hand;                    ///< hand position in the robot base frame, inches
  std::optional<Point2> state;    ///< thumb position in the material frame (ground truth), inches
  Measurement z;                  ///< channels in the reader's layout order
  std::size_t line = 0;           ///< 1-based line in the source
};

struct LogReaderOptions {
  bool require_state = false;     ///< a training corpus must have x, y
  /// What needs the state columns, for the message when they are missing.
  std::string state_needed_by = "a training corpus";
  /// If set, the measurement vector is arranged in this order and every channel must be present
  /// (extra measurement columns are then ignored). If unset, all prop.*/tact.* columns are used in file order.
  std::optional<ChannelLayout> expected;
  /// With `expected`: indices of the channels that must be present (those a model reads). The other
  /// expected channels are not read at all and are 0 in `z`. Empty: every expected channel.
  std::vector<std::size_t> required;
  double inches_per_unit = 1.0;   ///< scale applied to hand_x, hand_y, x, y
  /// Rows whose measurement has a non-finite value: false -> InputError; true -> row returned with
  /// `z` containing NaN, for the caller to skip and count.
  bool allow_nonfinite_measurements = false;
};

class LogReader {
 public:
  /// Reads and validates the header immediately. `source` names the stream in errors ("-" for stdin).
  LogReader(std::istream& in, std::string source, LogReaderOptions options = {});

  const ChannelLayout& channels() const { return channels_; }
  const std::string& source() const { return source_; }
  bool has_state_columns() const { return col_x_ >= 0; }

  /// Header problems that are not errors (channel-like unknown columns), as "FILE:1: field 'F': ...".
  const std::vector<std::string>& warnings() const { return warnings_; }

  /// Reads the next row; returns false at end of input. A final line without a newline that is
  /// incomplete (fewer fields than the header) throws TruncatedLineError. Lengths beyond
  /// limits::kMaxCoordinate inches and scan/swipe ids beyond limits::kMaxScanOrSwipe are errors.
  bool next(LogRow& row);

 private:
  std::istream& in_;
  std::string source_;
  LogReaderOptions options_;
  ChannelLayout channels_;
  std::vector<std::string> header_;
  std::vector<int> channel_columns_;  // for each channel in channels_, the CSV column (-1: not read)
  std::vector<std::string> warnings_;
  int col_scan_ = -1, col_swipe_ = -1, col_t_ = -1, col_hx_ = -1, col_hy_ = -1, col_x_ = -1, col_y_ = -1;
  std::size_t line_ = 0;
  std::string buf_;
  std::vector<std::string> fields_;
};

/// Splits one CSV line (RFC 4180 quoting) into fields. Returns false on an unterminated quote or on
/// text between a closing quote and the next comma ("0.5"7), with the reason in `problem` if given;
/// the last field is then the offending one.
bool split_csv_line(const std::string& line, std::vector<std::string>& fields, std::string* problem = nullptr);

/// The name an unknown column was probably meant to be ("prop_gap" -> "prop.gap", "Hand_X" ->
/// "hand_x", a channel of `expected` in another case), or empty if it does not look like one.
std::string likely_column(const std::string& column, const ChannelLayout* expected = nullptr);

}  // namespace hapticloc
