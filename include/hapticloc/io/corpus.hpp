#pragma once
// A whole corpus or log in memory (struct of arrays), with its sidecar. Training corpora must have
// states; logs may have them as ground truth.
#include <cstdint>
#include <functional>
#include <istream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hapticloc/core/channels.hpp"
#include "hapticloc/core/types.hpp"
#include "hapticloc/io/log_reader.hpp"
#include "hapticloc/io/sidecar.hpp"

namespace hapticloc {

struct Corpus {
  std::string source;            ///< file it was read from (for messages)
  ChannelLayout channels;
  std::vector<long> scan, swipe;
  std::vector<double> t;
  StateMatrix hand;              ///< N x 2, inches
  StateMatrix state;             ///< N x 2, inches; 0 rows if the file has no x, y
  MeasurementMatrix z;           ///< N x channels
  std::vector<std::size_t> line; ///< source line of each row
  Sidecar sidecar;
  std::string unit_origin;       ///< where the CSV's unit came from, for messages ("its sidecar", ...)
  std::vector<std::string> warnings;  ///< near-misses that are not errors (reader and sidecar)

  std::size_t size() const { return t.size(); }
  bool has_state() const { return state.rows() == static_cast<Eigen::Index>(size()) && size() > 0; }
  LogRow row(std::size_t i) const;
  /// z must match channels; all rows have a state or none. Grows every matrix by one row, which can
  /// cost O(size) per call (allocators that cannot grow in place, e.g. under ASan): for many rows use
  /// the batch overload.
  void append(const LogRow& r);
  /// Appends all `rows` with one resize of each matrix. Same checks as append(row).
  void append(const std::vector<LogRow>& rows);
};

struct CorpusReadOptions {
  bool require_state = false;
  std::string state_needed_by = "a training corpus";  ///< for the message when x, y are missing
  std::optional<ChannelLayout> expected;
  std::vector<std::size_t> required;  ///< see LogReaderOptions::required
  bool allow_nonfinite_measurements = false;  ///< see LogReaderOptions
  /// Unit of the CSV's lengths: `unit` if set (a command-line override), else the sidecar's, else
  /// `default_unit` (a log read against a map: the map's unit).
  std::string unit;
  std::string default_unit = "inch";
  std::string default_unit_origin = "the default";  ///< says where default_unit comes from
  /// Called now and then while reading a file, with bytes read and the file's size.
  std::function<void(std::uintmax_t, std::uintmax_t)> progress;
};

/// A data file opened for reading row by row (a log streamed through `localize`): the sidecar is
/// read and the unit resolved once, here, as read_corpus does.
struct OpenLog {
  std::string path;                  ///< "-" for standard input
  Sidecar sidecar;                   ///< its sidecar, or defaults
  std::string unit;                  ///< the unit the CSV is read in
  std::string unit_origin;           ///< where that unit came from
  std::uintmax_t size = 0;           ///< bytes, 0 for standard input or a pipe
  std::vector<std::string> warnings; ///< sidecar and header warnings
  std::unique_ptr<std::istream> file;
  std::unique_ptr<LogReader> reader;
};

/// Opens `path` ("-": standard input, which has no sidecar) with its sidecar. InputError on any
/// problem with the file, the sidecar or the header.
OpenLog open_log(const std::string& path, const CorpusReadOptions& options);

/// Reads CSV `path` and its sidecar `path.json` if present (else defaults). Throws InputError on
/// any problem, including an empty file or a header without rows.
Corpus read_corpus(const std::string& path, CorpusReadOptions options = {});

/// Same from an open stream (e.g. stdin); `source` names it in errors, `sidecar` gives the unit and
/// metadata (lengths in the stream are in sidecar.unit and are converted to inches).
Corpus read_corpus(std::istream& in, const std::string& source, CorpusReadOptions options = {},
                   Sidecar sidecar = {});

/// Writes CSV `path` (full precision) and sidecar `path.json`, each atomically.
void write_corpus(const std::string& path, const Corpus& corpus);

/// Path of the sidecar of a data file: "FILE.json".
std::string sidecar_path(const std::string& data_path);

}  // namespace hapticloc
