// The estimate CSV of `localize` (issue 9: out of the command, into io/), and its checked writes.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>
#include <sstream>

#include "hapticloc/core/error.hpp"
#include "hapticloc/io/estimate_writer.hpp"

namespace hapticloc {
namespace {

TEST(EstimateWriter, HeaderThenOneLinePerRecord) {
  std::ostringstream out;
  EstimateWriter w(out, "o.csv", true);
  EstimateRecord r;
  r.scan = 2;
  r.swipe = 7;
  r.t = 0.25;
  r.mean_x = 1.5;
  r.mean_y = -0.5;
  r.cov_xx = 0.01;
  r.cov_yy = 0.02;
  r.trace = 0.03;
  r.ess = 42;
  r.skipped = true;
  w.write(r);
  EXPECT_EQ(out.str(), std::string(EstimateWriter::header()) + "2,7,0.25,1.5,-0.5,0.01,0,0.02,0.03,0,0,42,1,0,0\n");
}

TEST(EstimateWriter, WritesTheStepsEvidenceAndResampling) {
  std::ostringstream out;
  EstimateWriter w(out, "o.csv", false);
  EstimateRecord r;
  r.log_evidence = -3.5;
  r.resampled = true;
  w.write(r);
  r.log_evidence = -std::numeric_limits<double>::infinity();
  r.resampled = false;
  w.write(r);
  EXPECT_EQ(out.str(), std::string(EstimateWriter::header()) + "0,0,0,0,0,0,0,0,0,0,0,0,0,-3.5,1\n" +
                           "0,0,0,0,0,0,0,0,0,0,0,0,0,-inf,0\n");
}

TEST(EstimateWriter, AFailedStreamIsAnOutputError) {
  std::ostringstream out;
  EstimateWriter w(out, "o.csv", false);
  out.setstate(std::ios::badbit);  // as a full disk leaves an ofstream
  try {
    w.write(EstimateRecord{});
    FAIL();
  } catch (const OutputError& e) {
    EXPECT_EQ(e.path(), "o.csv");
    EXPECT_THAT(e.what(), ::testing::HasSubstr("write failed"));
  }
}

}  // namespace
}  // namespace hapticloc
