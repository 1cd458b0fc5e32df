#pragma once
// A whole corpus or log in memory (struct of arrays), with its sidecar. Training corpora must have
// states; logs may have them as ground truth.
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
  std::optional<ChannelLayout> expected;
};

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
