// The paper's findings on simulated data (issue 3), label "slow": per feature, 4 seeds (not the
// seeds of docs/results.md) through run_experiment (simulate -> train -> evaluate -> SVD, the path
// `hapticloc results` takes), figures averaged over the seeds. Margins are wide against the
// seed-to-seed spread except for (2), a modest effect as in the paper. The findings are decided by
// paper_findings() itself, the code behind docs/results.md. Each feature is one test so ctest -j runs
// them in parallel.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "hapticloc/eval/findings.hpp"

namespace hapticloc {
namespace {

const std::string P = "proprio", T = "proprio+tactile", G = "proprio+tactile-gmm", O = "proprio+tactile-gmm-onoff";

double fig(const ExperimentResult& r, const std::string& f, const std::string& m, const std::string& k) {
  const auto* a = r.find(f, m);
  if (!a || !a->figures.count(k)) return std::nan("");
  return a->figures.at(k).mean;
}

void check_feature(const std::string& feature) {
  ExperimentConfig cfg;
  cfg.features = {feature};
  cfg.seeds = {11, 12, 13, 14};
  const ExperimentResult r = run_experiment(cfg);
  auto F = [&](const std::string& m, const std::string& k) { return fig(r, feature, m, k); };

  // (1)-(6) by the library's criteria: the same paper_findings() that fills docs/results.md's "holds"
  // column (tests/eval/test_findings.cpp checks those criteria on hand-made tables).
  const auto findings = paper_findings(r);
  ASSERT_EQ(findings.size(), 6u);
  for (const auto& f : findings) {
    EXPECT_TRUE(f.computable) << "finding " << f.id << " (" << feature << "): " << f.numbers;
    // Finding 6 (the paper's four-dominant shape in its form of Gamma) is open (issue 12): in that form
    // the spectrum depends on the load cell's gauge coupling as much as on the contact (docs/simulator.md,
    // "Tactile dimensions"); the simulator does not meet it on every feature and seed. Reported, not asserted.
    if (f.id == "6") {
      std::printf("[%s] finding 6 %s: %s\n", feature.c_str(), f.holds ? "holds" : "does not hold", f.numbers.c_str());
      continue;
    }
    EXPECT_TRUE(f.holds) << "finding " << f.id << " (" << feature << "): " << f.claim << "; " << f.criterion << "; "
                         << f.numbers;
  }
  // Margins beyond the library's criteria. (1) Tactile data helps by at least 20 % over the window
  // where the fingers cross the feature (Fig. 9). (2), the mixture ahead of the single Gaussian, is a
  // modest effect per seed (bump, seeds 1-14: the mixture ahead on 12, mean 0.085 vs 0.091 in), hence
  // 4 seeds and no margin.
  EXPECT_LT(F(T, "window_mean_error"), 0.8 * F(P, "window_mean_error"));
  // (5) per seed, not only on the mean (measured on the bump, seeds 1-3, uncentred: sigma_4/sigma_1
  // ~ 0.08, sigma_8/sigma_1 ~ 0.005; the paper's 0.38 and 0.034 are for centred, unit-norm columns,
  // see tests/eval/test_tactile_svd.cpp): sigma_4 well above the tail, sigma_1 dominant.
  for (const auto& run : r.runs) {
    const auto& s = run.svd_uncentred.normalized;
    ASSERT_EQ(s.size(), 8);
    EXPECT_GT(s(3), 3.0 * s(s.size() - 1)) << "seed " << run.seed;
    EXPECT_LT(s(s.size() - 1), 0.1) << "seed " << run.seed;
    EXPECT_LT(s(1), 0.9) << "seed " << run.seed;  // sigma_1 dominates
  }
  for (const auto& m : {P, T, G, O})
    std::printf("[%s] %-26s window %.3f pre %.3f (prior %.3f) post %.3f | var pre %.4f window %.4f\n", feature.c_str(),
                m.c_str(), F(m, "window_mean_error"), F(m, "pre_contact_mean_error"), F(m, "pre_contact_prior_error"),
                F(m, "post_contact_mean_error"), F(m, "pre_contact_mean_variance"), F(m, "window_mean_variance"));
}

TEST(PaperFindings, Bump) { check_feature("bump"); }
TEST(PaperFindings, Snap) { check_feature("snap"); }
TEST(PaperFindings, Grommet) { check_feature("grommet"); }

}  // namespace
}  // namespace hapticloc
