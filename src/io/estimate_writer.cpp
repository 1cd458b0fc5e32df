#include "hapticloc/io/estimate_writer.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "hapticloc/core/error.hpp"

namespace hapticloc {

const char* EstimateWriter::header() {
  return "scan,swipe,t,mean_x,mean_y,cov_xx,cov_xy,cov_yy,trace,max_x,max_y,ess,skipped,log_evidence,resampled\n";
}

EstimateWriter::EstimateWriter(std::ostream& out, std::string name, bool flush_rows)
    : out_(out), name_(std::move(name)), flush_rows_(flush_rows) {
  out_ << header();
  if (flush_rows_) out_.flush();
  check();
}

void EstimateWriter::write(const EstimateRecord& r) {
  char line[512];
  // One write per row: a reader of the stream sees whole lines.
  const int n = std::snprintf(line, sizeof line, "%ld,%ld,%.17g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.6g,%d,%.9g,%d\n",
                              r.scan, r.swipe, r.t, r.mean_x, r.mean_y, r.cov_xx, r.cov_xy, r.cov_yy, r.trace, r.max_x,
                              r.max_y, r.ess, r.skipped ? 1 : 0, r.log_evidence, r.resampled ? 1 : 0);
  out_.write(line, n);
  if (flush_rows_) out_.flush();
  check();
}

void EstimateWriter::check() {
  if (out_) return;
  const int err = errno;
  throw OutputError(name_, std::string("write failed: ") + (err ? std::strerror(err) : "stream error"));
}

}  // namespace hapticloc
