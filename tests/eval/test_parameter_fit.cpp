// Issue 10: fit_parameters on simulated corpora whose generating noise is known: the fitted Sigma_t
// and Q recover it within a stated factor, fitted values never score worse on held-out data than the
// paper's defaults, folds follow scans or swipes, and the fitter's Eq. 9 equals the model's.
#include "hapticloc/eval/parameter_fit.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "hapticloc/core/error.hpp"
#include "hapticloc/models/model_registry.hpp"

namespace hapticloc {
namespace {

// Four tactile channels that vary smoothly over the state (unit amplitude), of one sensor "s".
Measurement field(Point2 p) {
  Measurement z(4);
  z << std::sin(3.0 * p.x), std::cos(2.5 * p.y), std::sin(2.0 * (p.x + p.y)), std::cos(3.0 * p.x - 1.5 * p.y);
  return z;
}

// `scans` scans of swipes along +x over [0, 1.2] x [0, 1.2], every 0.03 in, rows 0.1 in apart.
// Measurement noise N(0, noise^2) per channel; the true state moves by the hand's step plus
// N(0, q) per axis (Eq. 3), the hand by exactly 0.03 in.
Corpus corpus(std::uint64_t seed, int scans, double noise, double q) {
  Rng rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  Corpus c;
  c.source = "sim.csv";
  c.channels = ChannelLayout({"tact.s.0", "tact.s.1", "tact.s.2", "tact.s.3"});
  std::vector<LogRow> rows;
  for (int s = 0; s < scans; ++s)
    for (int w = 0; w <= 12; ++w) {
      Point2 x{0.0, 0.1 * w}, hand{10.0, 5.0 + 0.1 * w};
      for (int i = 0; i <= 40; ++i) {
        LogRow r;
        r.scan = s;
        r.swipe = w;
        r.t = 0.01 * i;
        r.hand = hand;
        r.state = x;
        r.z = field(x);
        for (int k = 0; k < 4; ++k) r.z[k] += noise * n(rng);
        rows.push_back(r);
        hand.x += 0.03;
        x.x += 0.03 + std::sqrt(q) * n(rng);
        x.y += std::sqrt(q) * n(rng);
      }
    }
  c.append(rows);
  return c;
}

FitConfig config(std::vector<std::string> models) {
  FitConfig cfg;
  cfg.models = std::move(models);
  cfg.max_rows_per_fold = 150;
  cfg.max_swipes_per_fold = 13;
  cfg.threads = 2;
  return cfg;
}

const FittedParameter& get(const FitResult& r, const std::string& model, const std::string& name) {
  const auto* p = r.fitted.find(model, name);
  if (!p) throw std::runtime_error("not fitted: " + model + " " + name);
  return *p;
}

TEST(ParameterFit, SigmaTRecoversTheMeasurementNoise) {
  // Eq. 9 predicts a new measurement from a stored one at (nearly) the same state: their difference
  // has variance 2 noise^2, which the fitted Sigma_t must recover within a factor of 2.
  for (double noise : {0.02, 0.08}) {
    auto cfg = config({"tactile-gmm"});
    cfg.fit_filter = false;
    const FitResult r = fit_parameters(corpus(3, 4, noise, 0.0), cfg);
    const double st = get(r, "tactile-gmm", "gmm_sigma_t").value, want = 2 * noise * noise;
    EXPECT_GT(st, want / 2) << "noise " << noise;
    EXPECT_LT(st, want * 2) << "noise " << noise;
    EXPECT_EQ(r.fitted.folds, "4 folds by scan");
  }
}

TEST(ParameterFit, ProcessNoiseIsRecovered) {
  // Motion noise q = (0.02 in)^2 per axis: the fitted Q is within a factor of 4 of it.
  // (The local-Gaussian model: its lattice is coarse, so the many held-out filter runs stay quick.)
  const double q = 0.02 * 0.02;
  auto cfg = config({"tactile"});
  const FitResult r = fit_parameters(corpus(5, 4, 0.03, q), cfg);
  const double fitted = get(r, "tactile", "process_var").value;
  EXPECT_GT(fitted, q / 4);
  EXPECT_LT(fitted, q * 4);
}

TEST(ParameterFit, FittedIsNeverWorseThanTheDefaultsOnHeldOutData) {
  auto cfg = config({"tactile", "tactile-gmm"});
  cfg.max_swipes_per_fold = 3;
  cfg.max_rows_per_fold = 100;
  const FitResult r = fit_parameters(corpus(7, 3, 0.05, 0.0002), cfg);
  ASSERT_EQ(r.fitted.values.size(), 2u * 2u + 2u * 2u);  // k, floor / Sigma_x, Sigma_t; Q, re-draw each
  for (const auto& v : r.fitted.values) {
    ASSERT_TRUE(std::isfinite(v.score)) << v.model << " " << v.name;
    if (v.criterion.find("log-likelihood") != std::string::npos)
      EXPECT_GE(v.score, v.default_score) << v.model << " " << v.name;
    else
      EXPECT_LE(v.score, v.default_score) << v.model << " " << v.name;
    EXPECT_GT(v.candidates, 1u);
  }
  // Every validation curve contains the default, exactly one chosen point per sweep's parameter.
  std::size_t defaults = 0;
  for (const auto& p : r.curves) defaults += p.is_default;
  EXPECT_GE(defaults, r.fitted.values.size());
  EXPECT_EQ(validation_curves_csv(r).rfind("model,parameter,criterion,value,score,default,chosen\n", 0), 0u);
}

TEST(ParameterFit, FoldsBySwipeWhenTooFewScans) {
  auto cfg = config({"tactile"});
  cfg.fit_filter = false;
  cfg.folds = 3;
  const FitResult r = fit_parameters(corpus(9, 1, 0.05, 0.0), cfg);
  EXPECT_EQ(r.fitted.folds, "3 folds by swipe");
  Corpus one = corpus(9, 1, 0.05, 0.0);
  for (auto& s : one.swipe) s = 0;  // a single swipe cannot be split
  EXPECT_THROW(fit_parameters(one, cfg), ConfigError);
  cfg.models = {"nope"};
  EXPECT_THROW(fit_parameters(corpus(9, 1, 0.05, 0.0), cfg), ConfigError);
}

TEST(ParameterFit, MixtureLikelihoodsEqualTheModel) {
  const auto map = HapticMap::build(corpus(11, 2, 0.05, 0.0), MapConfig{30});
  const std::vector<std::vector<std::size_t>> groups{{0, 1, 2, 3}};
  Rng rng(2);
  std::uniform_real_distribution<double> u(-0.2, 1.4);
  for (double sx : {1e-4, 0.0075}) {
    const std::vector<double> sts{0.001, 0.01, 0.1};
    for (int i = 0; i < 10; ++i) {
      const Point2 x{u(rng), u(rng)};
      const Measurement z = field({u(rng), u(rng)});
      const auto got = mixture_log_likelihoods(*map, groups, x, z, sx, sts, 4.0, 30);
      for (std::size_t t = 0; t < sts.size(); ++t) {
        ModelConfig mc;
        mc.state_grid = 0.0;
        mc.gmm_sigma_x = sx;
        mc.gmm_sigma_t = sts[t];
        const auto m = make_model("tactile-gmm", map, mc);
        StateMatrix s(1, 2);
        s << x.x, x.y;
        Eigen::VectorXd out(1);
        m->log_likelihood(s, z, out);
        EXPECT_NEAR(got[t], out[0], 1e-9 * std::max(1.0, std::abs(out[0]))) << sx << " " << sts[t];
      }
    }
  }
}

TEST(ParameterFit, ApplyFittedSkipsOverriddenValues) {
  FittedParameters f;
  f.values.push_back({"tactile", "k", 12, 30, "held-out log-likelihood", 0, 0, 2});
  f.values.push_back({"tactile", "process_var", 0.001, 0.0004, "held-out filter error", 0, 0, 2});
  f.values.push_back({"tactile-gmm", "gmm_sigma_x", 1e-4, 0.0075, "held-out log-likelihood", 0, 0, 2});
  ModelConfig mc;
  FilterConfig fc;
  const auto applied = apply_fitted(f, "tactile", mc, fc, {"process_var"});
  EXPECT_EQ(applied, std::vector<std::string>{"k"});
  EXPECT_EQ(mc.k, 12u);
  EXPECT_EQ(fc.process_var, 0.0004);  // overridden: kept
  EXPECT_EQ(mc.gmm_sigma_x, 0.0075);  // another model's value
}

}  // namespace
}  // namespace hapticloc
