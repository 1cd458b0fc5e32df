#pragma once
// The estimate CSV of `hapticloc localize` (docs/data-format.md): one row per log row, written as
// soon as it is known. Every write is checked.
#include <ostream>
#include <string>

namespace hapticloc {

/// One output row: the belief after a log row (inches, inches^2).
struct EstimateRecord {
  long scan = 0, swipe = 0;
  double t = 0;
  double mean_x = 0, mean_y = 0;
  double cov_xx = 0, cov_xy = 0, cov_yy = 0;
  double trace = 0;
  double max_x = 0, max_y = 0;   ///< the highest-weight particle
  double ess = 0;                ///< effective sample size
  bool skipped = false;          ///< the row's measurement was not finite: prediction only
  double log_evidence = 0;       ///< log p(z_t | z_1:t-1) of the step (NaN when skipped, -inf if all underflowed)
  bool resampled = false;        ///< the step resampled and re-drew particles (not on a swipe's first step)
};

class EstimateWriter {
 public:
  /// Writes the header. `name` names the output in errors; `flush_rows` flushes after every row (a
  /// consumer behind a pipe then never waits on a buffer, and a killed run leaves complete lines).
  EstimateWriter(std::ostream& out, std::string name, bool flush_rows);
  /// Throws OutputError if the stream has failed (disk full, closed pipe).
  void write(const EstimateRecord& r);
  static const char* header();

 private:
  void check();
  std::ostream& out_;
  std::string name_;
  bool flush_rows_;
};

}  // namespace hapticloc
