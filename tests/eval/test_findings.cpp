// paper_findings on hand-made results tables: a table where every finding holds, and for each
// finding a change of one figure that breaks that finding alone; a missing model is "n/a".
#include "hapticloc/eval/findings.hpp"

#include <gtest/gtest.h>

#include <map>

namespace hapticloc {
namespace {

const std::string P = "proprio", T = "proprio+tactile", G = "proprio+tactile-gmm", O = "proprio+tactile-gmm-onoff";

Stat mean_of(double v) {
  Stat s;
  s.mean = s.min = s.max = v;
  s.n = 1;
  return s;
}

struct Table {
  std::map<std::string, std::map<std::string, double>> figures;  // model -> figure -> mean
  Eigen::VectorXd spectrum = (Eigen::VectorXd(8) << 1.0, 0.6, 0.5, 0.3, 0.1, 0.05, 0.03, 0.02).finished();
  // Standardized (the paper's form), per seed: seed 1 and seed 2.
  Eigen::VectorXd standardized1 = (Eigen::VectorXd(8) << 1.0, 0.62, 0.55, 0.38, 0.13, 0.10, 0.03, 0.02).finished();
  Eigen::VectorXd standardized2 = (Eigen::VectorXd(8) << 1.0, 0.7, 0.6, 0.3, 0.2, 0.1, 0.03, 0.02).finished();

  // Every finding holds, each by a clear margin.
  Table() {
    figures[P] = {{"window_mean_error", 0.30}};
    figures[T] = {{"window_mean_error", 0.10}};
    figures[G] = {{"window_mean_error", 0.08}, {"pre_contact_mean_error", 0.20}};
    figures[O] = {{"pre_contact_mean_error", 0.60}, {"pre_contact_prior_error", 0.65}, {"window_mean_variance", 0.01},
                  {"pre_contact_mean_variance", 0.20}, {"post_contact_mean_error", 0.08}};
  }
  ExperimentResult result(const std::string& feature = "bump") const {
    ExperimentResult r;
    for (std::uint64_t seed : {1, 2}) {
      ExperimentRun run;
      run.feature = feature;
      run.seed = seed;
      run.svd_uncentred.normalized = spectrum;
      run.svd_standardized.normalized = seed == 1 ? standardized1 : standardized2;
      r.runs.push_back(run);
    }
    for (const auto& [model, figs] : figures) {
      ModelAggregate a;
      a.feature = feature;
      a.model = model;
      for (const auto& [k, v] : figs) a.figures[k] = mean_of(v);
      r.aggregates.push_back(a);
    }
    return r;
  }
};

std::map<std::string, Finding> by_id(const std::vector<Finding>& fs) {
  std::map<std::string, Finding> out;
  for (const auto& f : fs) out[f.id] = f;
  return out;
}

void expect_only_broken(const Table& t, const std::string& broken) {
  const auto f = by_id(paper_findings(t.result()));
  ASSERT_EQ(f.size(), 6u);
  for (const auto& [id, x] : f) {
    EXPECT_TRUE(x.computable) << id;
    EXPECT_EQ(x.holds, id != broken) << "finding " << id << ": " << x.numbers;
  }
}

TEST(PaperFindings, AllHoldOnATableThatMeetsEveryCriterion) {
  const Table t;
  const auto fs = paper_findings(t.result());
  ASSERT_EQ(fs.size(), 6u);
  for (const auto& f : fs) {
    EXPECT_EQ(f.feature, "bump");
    EXPECT_TRUE(f.computable) << f.id;
    EXPECT_TRUE(f.holds) << f.id << ": " << f.numbers;
    EXPECT_FALSE(f.criterion.empty());
  }
  EXPECT_NE(fs[0].numbers.find("0.100"), std::string::npos) << fs[0].numbers;  // the measured values are shown
}

TEST(PaperFindings, Finding1FailsWhenTactileDoesNotHelp) {
  Table t;
  t.figures[T]["window_mean_error"] = 0.31;
  t.figures[G]["window_mean_error"] = 0.31;  // keep 2 (gmm <= tactile) true
  expect_only_broken(t, "1");
}

TEST(PaperFindings, Finding2FailsWhenTheMixtureIsWorse) {
  Table t;
  t.figures[G]["window_mean_error"] = 0.11;
  expect_only_broken(t, "2");
  t.figures[G]["window_mean_error"] = 0.10;  // equal is enough ("<=")
  expect_only_broken(t, "");
}

TEST(PaperFindings, Finding3FailsOnEachOfItsThreeConditions) {
  {
    Table t;  // on/off localizes before contact: error well below the prior's
    t.figures[O]["pre_contact_mean_error"] = 0.3;
    t.figures[G]["pre_contact_mean_error"] = 0.2;
    expect_only_broken(t, "3");
  }
  {
    Table t;  // no variance drop at contact
    t.figures[O]["window_mean_variance"] = 0.15;
    expect_only_broken(t, "3");
  }
  {
    Table t;  // the plain mixture does not localize earlier
    t.figures[G]["pre_contact_mean_error"] = 0.61;
    expect_only_broken(t, "3");
  }
}

TEST(PaperFindings, Finding4FailsAtOrAboveAFifthOfAnInch) {
  Table t;
  t.figures[O]["post_contact_mean_error"] = 0.2;
  expect_only_broken(t, "4");
  t.figures[O]["post_contact_mean_error"] = 0.199;
  expect_only_broken(t, "");
}

TEST(PaperFindings, Finding5FailsWithoutALongSmallTail) {
  Table t;
  t.spectrum << 1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3;  // flat: no dominant values
  expect_only_broken(t, "5");
  Table u;
  u.spectrum << 1.0, 0.2, 0.1, 0.02, 0.015, 0.012, 0.011, 0.01;  // sigma_4 barely above the tail
  expect_only_broken(u, "5");
  SvdFindingThresholds loose;
  loose.fourth_over_last_min = 1.5;
  EXPECT_TRUE(by_id(paper_findings(u.result(), loose))["5"].holds);
}

// Finding 6 holds only if every seed has the paper's shape; the bounds are inclusive (seed 2 sits on both).
TEST(PaperFindings, Finding6FailsWhenOneSeedLacksTheFourDominantDimensions) {
  Table t;
  t.standardized2(3) = 0.29;  // sigma_4 too small on seed 2
  expect_only_broken(t, "6");
  EXPECT_NE(by_id(paper_findings(t.result()))["6"].numbers.find("1 of 2 seeds"), std::string::npos);
  Table u;
  u.standardized1(4) = 0.21;  // a fifth dimension on seed 1
  expect_only_broken(u, "6");
  SvdFindingThresholds loose;
  loose.four_dominant.fifth_max = 0.25;
  EXPECT_TRUE(by_id(paper_findings(u.result(), loose))["6"].holds);
  Table none;
  none.standardized1.resize(0);
  none.standardized2.resize(0);
  EXPECT_FALSE(by_id(paper_findings(none.result()))["6"].computable);
}

TEST(PaperFindings, AMissingModelOrFigureIsNotComputable) {
  Table t;
  t.figures.erase(O);
  const auto f = by_id(paper_findings(t.result()));
  EXPECT_TRUE(f.at("1").computable && f.at("1").holds);
  EXPECT_TRUE(f.at("2").computable && f.at("2").holds);
  EXPECT_FALSE(f.at("3").computable);
  EXPECT_FALSE(f.at("3").holds);
  EXPECT_FALSE(f.at("4").computable);
  Table no_svd;
  no_svd.spectrum.resize(0);
  EXPECT_FALSE(by_id(paper_findings(no_svd.result()))["5"].computable);
}

TEST(PaperFindings, OneSetPerFeatureInOrderOfFirstAppearance) {
  const Table t;
  ExperimentResult r = t.result("snap");
  const ExperimentResult b = t.result("bump");
  r.runs.insert(r.runs.end(), b.runs.begin(), b.runs.end());
  r.aggregates.insert(r.aggregates.end(), b.aggregates.begin(), b.aggregates.end());
  const auto fs = paper_findings(r);
  ASSERT_EQ(fs.size(), 12u);
  EXPECT_EQ(fs.front().feature, "snap");
  EXPECT_EQ(fs.back().feature, "bump");
}

}  // namespace
}  // namespace hapticloc
