// Issue 10: fit_parameters on simulated corpora whose generating noise is known: the fitted Sigma_t
// and Q recover it within a stated factor, fitted values never score worse on held-out data than the
// paper's defaults, folds follow scans or swipes, and the fitter's Eq. 9 equals the model's.
#include "hapticloc/eval/parameter_fit.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "hapticloc/core/error.hpp"
#include "hapticloc/models/lazy_mixture_model.hpp"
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

// Two tactile sensors "a" and "b" (field() each, b's shifted) with different measurement noise, and
// two proprioceptive channels (a smooth function of the state plus noise 0.05): the sensor groups
// of a product model (Eq. 8) that should get different values.
Corpus two_sensors(std::uint64_t seed, int scans, double noise_a, double noise_b) {
  Rng rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  Corpus c;
  c.source = "sim2.csv";
  c.channels = ChannelLayout({"prop.p0", "prop.p1", "tact.a.0", "tact.a.1", "tact.a.2", "tact.a.3", "tact.b.0", "tact.b.1",
                              "tact.b.2", "tact.b.3"});
  std::vector<LogRow> rows;
  for (int s = 0; s < scans; ++s)
    for (int w = 0; w <= 12; ++w) {
      Point2 x{0.0, 0.1 * w};
      for (int i = 0; i <= 40; ++i) {
        LogRow r;
        r.scan = s;
        r.swipe = w;
        r.t = 0.01 * i;
        r.hand = {10.0 + x.x, 5.0 + x.y};
        r.state = x;
        r.z = Measurement(10);
        r.z[0] = std::sin(1.5 * x.x) + 0.05 * n(rng);
        r.z[1] = std::cos(1.5 * x.y) + 0.05 * n(rng);
        const Measurement fa = field(x), fb = field({x.y + 0.3, x.x + 0.2});
        for (int k = 0; k < 4; ++k) r.z[2 + k] = fa[k] + noise_a * n(rng), r.z[6 + k] = fb[k] + noise_b * n(rng);
        rows.push_back(r);
        x.x += 0.03;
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
  ASSERT_EQ(r.fitted.values.size(), 2u + 3u + 2u * 2u);  // k, floor / Sigma_x, Sigma_t, its shape; Q, re-draw each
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
  EXPECT_EQ(validation_curves_csv(r).rfind("model,parameter,criterion,value,score,default,chosen,group\n", 0), 0u);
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

// Issue 10, per sensor group: each tactile sensor's Sigma_x and Sigma_t are those a fit of that
// sensor alone chooses (the groups are independent factors of Eq. 8, scored on the same held-out
// rows), so the noisier sensor gets its larger Sigma_t (a shared value could not serve both); the
// groups are stored with their names, and every group's value scores at least its default.
TEST(ParameterFit, SigmaTIsFittedPerSensorGroup) {
  auto cfg = config({"tactile-gmm", "proprio+tactile"});
  cfg.fit_filter = false;
  const double na = 0.02, nb = 0.08;
  const Corpus both = two_sensors(3, 4, na, nb);
  const FitResult r = fit_parameters(both, cfg);
  const auto* a = r.fitted.find("tactile-gmm", "gmm_sigma_t", "tact.a");
  const auto* b = r.fitted.find("tactile-gmm", "gmm_sigma_t", "tact.b");
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(r.fitted.find("tactile-gmm", "gmm_sigma_t"), nullptr);  // no model-wide value for a two-group model
  EXPECT_GT(b->value, 4 * a->value) << a->value << " " << b->value;  // (nb / na)^2 = 16
  for (const char* sensor : {"a", "b"}) {
    auto one = cfg;
    one.models = {"tactile-gmm"};
    one.model.tactile_channels = std::string("tact.") + sensor + ".*";
    const FitResult alone = fit_parameters(both, one);
    for (const char* p : {"gmm_sigma_x", "gmm_sigma_t"}) {
      const auto* solo = alone.fitted.find("tactile-gmm", p);
      ASSERT_NE(solo, nullptr);
      EXPECT_EQ(r.fitted.find("tactile-gmm", p, std::string("tact.") + sensor)->value, solo->value) << sensor << " " << p;
    }
  }
  ASSERT_NE(r.fitted.find("tactile-gmm", "gmm_sigma_x", "tact.a"), nullptr);
  // proprio+tactile: k and the floor for each of its three parts.
  for (const char* g : {"prop", "tact.a", "tact.b"})
    for (const char* p : {"k", "floor_fraction"}) EXPECT_NE(r.fitted.find("proprio+tactile", p, g), nullptr) << g << " " << p;
  for (const auto& v : r.fitted.values) {
    EXPECT_FALSE(v.group.empty()) << v.model << " " << v.name;
    EXPECT_GE(v.score, v.default_score) << v.model << " " << v.group << " " << v.name;
  }
  // The curves name the group.
  EXPECT_NE(validation_curves_csv(r).find(",tact.b\n"), std::string::npos);
}

// A group's value reaches its part: the product with an override for one group equals the
// per-group Eq. 9 at that group's Sigma_t (and differs from the model-wide value's).
TEST(ParameterFit, GroupValuesAreUsedByTheModel) {
  const auto map = HapticMap::build(two_sensors(5, 2, 0.02, 0.08), MapConfig{30});
  const std::vector<std::vector<std::size_t>> chans{{2, 3, 4, 5}, {6, 7, 8, 9}};
  ModelConfig mc;
  mc.state_grid = 0.0;
  mc.gmm_sigma_x = 0.002;
  mc.gmm_sigma_t = 0.001;
  mc.groups["tact.b"].gmm_sigma_t = 0.02;
  mc.groups["tact.a"].gmm_sigma_x = 0.0005;
  const auto m = make_model("tactile-gmm", map, mc);
  ModelConfig wide = mc;
  wide.groups.clear();
  const auto mw = make_model("tactile-gmm", map, wide);
  Rng rng(4);
  std::uniform_real_distribution<double> u(0.0, 1.2);
  for (int i = 0; i < 8; ++i) {
    const Point2 x{u(rng), u(rng)};
    Measurement z = map->measurements().row(static_cast<Eigen::Index>(i * 37)).transpose();
    StateMatrix s(1, 2);
    s << x.x, x.y;
    Eigen::VectorXd got(1), w(1);
    m->log_likelihood(s, z, got);
    mw->log_likelihood(s, z, w);
    const auto pa = mixture_group_log_likelihoods(*map, {chans[0]}, x, z, 0.0005, {{0.001}}, 4.0, 30);
    const auto pb = mixture_group_log_likelihoods(*map, {chans[1]}, x, z, 0.002, {{0.02}}, 4.0, 30);
    const double want = pa[0][0] + pb[0][0];
    EXPECT_NEAR(got[0], want, 1e-9 * std::max(1.0, std::abs(want))) << i;
    EXPECT_GT(std::abs(got[0] - w[0]), 1e-3) << i;
  }
  // k per group: proprio+tactile's proprio part with k = 5 is the proprio model with k = 5.
  ModelConfig kc;
  kc.state_grid = 0.0;
  kc.groups["prop"].k = 5;
  ModelConfig k5 = kc;
  k5.groups.clear();
  k5.k = 5;
  ModelConfig exact;
  exact.state_grid = 0.0;
  const auto pt = make_model("proprio+tactile", map, kc), p5 = make_model("proprio", map, k5),
             t30 = make_model("tactile", map, exact), p30 = make_model("proprio", map, exact);
  for (int i = 0; i < 5; ++i) {
    StateMatrix s(1, 2);
    s << u(rng), u(rng);
    const Measurement z = map->measurements().row(static_cast<Eigen::Index>(i * 53)).transpose();
    Eigen::VectorXd a(1), b(1), c(1), d(1);
    pt->log_likelihood(s, z, a);
    p5->log_likelihood(s, z, b);
    t30->log_likelihood(s, z, c);
    p30->log_likelihood(s, z, d);
    EXPECT_NEAR(a[0], b[0] + c[0], 1e-9 * std::max(1.0, std::abs(a[0]))) << i;
    EXPECT_GT(std::abs(b[0] - d[0]), 1e-6) << i;  // k = 5 differs from k = 30 here
  }
  kc.groups["prop"].k = map->size() + 1;
  EXPECT_THROW(make_model("proprio+tactile", map, kc), ConfigError);
}

// Sigma_t per channel (ModelConfig::gmm_sigma_t_per_channel): the model equals Eq. 9 with
// Sigma_t = diag(sigma_t * v_c / mean v), exactly, and on its lattice within the lattice's error.
TEST(ParameterFit, PerChannelSigmaTIsTheWeightedKernel) {
  Corpus c = two_sensors(6, 2, 0.02, 0.08);
  c.z.col(2) *= 10.0;  // one channel of sensor a with a 10x larger spread
  const auto map = HapticMap::build(c, MapConfig{30});
  const std::vector<std::size_t> a{2, 3, 4, 5};
  const auto w = sigma_t_weights(*map, a);
  EXPECT_GT(w[0], 3.0);  // 100 v / ((100 v + 3 v) / 4)
  ModelConfig mc;
  mc.state_grid = 0.0;
  mc.tactile_channels = "tact.a.*";
  mc.gmm_sigma_x = 0.002;
  mc.gmm_sigma_t = 0.01;
  mc.gmm_sigma_t_per_channel = true;
  const auto m = make_model("tactile-gmm", map, mc);
  ModelConfig lat = mc;
  lat.state_grid = -1.0;
  const auto ml = make_model("tactile-gmm", map, lat);
  ModelConfig shared = mc;
  shared.gmm_sigma_t_per_channel = false;
  const auto ms = make_model("tactile-gmm", map, shared);
  for (int i = 0; i < 8; ++i) {
    const auto r = static_cast<Eigen::Index>(i * 41 + 7);
    const Point2 x{map->states()(r, 0) + 0.01, map->states()(r, 1) - 0.01};
    const Measurement z = map->measurements().row(r + 1).transpose();
    StateMatrix s(1, 2);
    s << x.x, x.y;
    Eigen::VectorXd got(1), on_lattice(1), sh(1);
    m->log_likelihood(s, z, got);
    ml->log_likelihood(s, z, on_lattice);
    ms->log_likelihood(s, z, sh);
    const double want = mixture_group_log_likelihoods(*map, {a}, x, z, 0.002, {{0.01}}, 4.0, 30, {w})[0][0];
    EXPECT_NEAR(got[0], want, 1e-9 * std::max(1.0, std::abs(want))) << i;
    EXPECT_NEAR(on_lattice[0], got[0], 1.0) << i;
    EXPECT_GT(std::abs(sh[0] - got[0]), 1.0) << i;  // the shared kernel is another density
  }
}

TEST(ParameterFit, ApplyFittedSetsGroupValues) {
  FittedParameters f;
  f.values.push_back({"tactile-gmm", "gmm_sigma_t", 0.02, 0.001, "held-out log-likelihood", 0, 0, 2, "tact.b"});
  f.values.push_back({"tactile-gmm", "gmm_sigma_t", 0.003, 0.001, "held-out log-likelihood", 0, 0, 2, "tact.a"});
  f.values.push_back({"tactile-gmm", "gmm_sigma_x", 1e-4, 0.0075, "held-out log-likelihood", 0, 0, 2, "tact.a"});
  ModelConfig mc;
  FilterConfig fc;
  EXPECT_EQ(apply_fitted(f, "tactile-gmm", mc, fc), (std::vector<std::string>{"gmm_sigma_t", "gmm_sigma_x"}));
  EXPECT_EQ(mc.groups.at("tact.b").gmm_sigma_t, 0.02);
  EXPECT_EQ(mc.for_group("tact.a").gmm_sigma_x, 1e-4);
  EXPECT_EQ(mc.for_group("tact.b").gmm_sigma_x, 0.0075);
  EXPECT_EQ(mc.gmm_sigma_t, 0.001);  // the model-wide value is untouched
  ModelConfig given;
  EXPECT_EQ(apply_fitted(f, "tactile-gmm", given, fc, {"gmm_sigma_t"}), std::vector<std::string>{"gmm_sigma_x"});
  EXPECT_FALSE(given.for_group("tact.b").groups.size());
  EXPECT_EQ(given.for_group("tact.b").gmm_sigma_t, 0.001);  // an option overrides every group
}

TEST(ParameterFit, ApplyFittedSkipsOverriddenValues) {
  FittedParameters f;
  f.values.push_back({"tactile", "k", 12, 30, "held-out log-likelihood", 0, 0, 2, ""});
  f.values.push_back({"tactile", "process_var", 0.001, 0.0004, "held-out filter error", 0, 0, 2, ""});
  f.values.push_back({"tactile-gmm", "gmm_sigma_x", 1e-4, 0.0075, "held-out log-likelihood", 0, 0, 2, ""});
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
