#pragma once
// CSV reader for corpora and logs (docs/data-format.md). Reads row by row from any stream, so a log
// can be piped in live from a robot. Columns come in any order; unknown columns are ignored.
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
  /// If set, the measurement vector is arranged in this order and every channel must be present
  /// (extra measurement columns are then ignored). If unset, all prop.*/tact.* columns are used in file order.
  std::optional<ChannelLayout> expected;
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

  /// Reads the next row; returns false at end of input. A final line without a newline that is
  /// incomplete (fewer fields than the header) is reported as a truncated line via InputError.
  bool next(LogRow& row);

 private:
  std::istream& in_;
  std::string source_;
  LogReaderOptions options_;
  ChannelLayout channels_;
  std::vector<std::string> header_;
  std::vector<int> channel_columns_;  // for each channel in channels_, the CSV column
  int col_scan_ = -1, col_swipe_ = -1, col_t_ = -1, col_hx_ = -1, col_hy_ = -1, col_x_ = -1, col_y_ = -1;
  std::size_t line_ = 0;
  std::string buf_;
  std::vector<std::string> fields_;
};

/// Splits one CSV line (RFC 4180 quoting) into fields.
/// Returns false on an unterminated quote.
bool split_csv_line(const std::string& line, std::vector<std::string>& fields);

}  // namespace hapticloc
