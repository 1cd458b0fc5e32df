// The reductions behind docs/results.md on constructed runs: features_of, stat_of, min_swipes_for,
// summary_figures and aggregate_runs, each against values computed by hand.
#include "hapticloc/eval/experiment.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "hapticloc/core/error.hpp"

namespace hapticloc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

CurveBin bin(double pos, double err, std::size_t swipes, double var = 0.01, double prior = 1.0) {
  return {pos, 10, swipes, err, var, prior};
}

ModelEvaluation model(const std::string& name, std::vector<CurveBin> curve, double window_error = 0.5) {
  ModelEvaluation m;
  m.model = name;
  m.curve = std::move(curve);
  m.summary.window_mean_error = window_error;
  m.wall_s = 2.0;
  m.steps = 100;
  return m;
}

ExperimentRun run(const std::string& feature, std::uint64_t seed, std::vector<ModelEvaluation> models) {
  ExperimentRun r;
  r.feature = feature;
  r.seed = seed;
  r.evaluation.feature = feature;
  r.evaluation.test_swipes = 4;  // bins need 2 swipes
  r.evaluation.feature_radius = 0.1;
  r.evaluation.models = std::move(models);
  return r;
}

TEST(Experiment, FeaturesInOrderOfFirstAppearance) {
  const std::vector<ExperimentRun> runs{run("snap", 1, {}), run("bump", 1, {}), run("snap", 2, {}), run("grommet", 1, {})};
  EXPECT_EQ(features_of(runs), (std::vector<std::string>{"snap", "bump", "grommet"}));
  EXPECT_TRUE(features_of({}).empty());
}

TEST(Experiment, StatOfIgnoresNonFiniteValues) {
  const Stat s = stat_of({1.0, 2.0, 3.0, kNaN, std::numeric_limits<double>::infinity()});
  EXPECT_EQ(s.n, 3u);
  EXPECT_DOUBLE_EQ(s.mean, 2.0);
  EXPECT_NEAR(s.sd, std::sqrt(2.0 / 3.0), 1e-12);  // population sd
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 3.0);
  const Stat none = stat_of({kNaN});
  EXPECT_EQ(none.n, 0u);
  EXPECT_TRUE(std::isnan(none.mean));
}

TEST(Experiment, MinSwipesIsHalfTheTestSwipesAtLeastOne) {
  EXPECT_EQ(min_swipes_for(0), 1u);
  EXPECT_EQ(min_swipes_for(1), 1u);
  EXPECT_EQ(min_swipes_for(20), 10u);
  EXPECT_EQ(min_swipes_for(21), 10u);
}

TEST(SummaryFigures, CurveSummaryFieldsPlusPriorErrorsOverTheSameBinsAndRates) {
  Evaluation ev;
  ev.test_swipes = 4;
  ev.feature_radius = 0.1;
  ModelEvaluation m = model("proprio", {bin(-0.3, 1, 4, 0.1, 2.0), bin(-0.2, 1, 1, 0.1, 50.0), bin(-0.15, 1, 2, 0.1, 4.0),
                                        bin(-0.1, 1, 4, 0.1, 6.0), bin(0.0, 1, 4, 0.1, 8.0), bin(0.1, 1, 4, 0.1, 10.0),
                                        bin(0.2, 1, 4, 0.1, 99.0)});
  m.summary.min_mean_error = 0.11;
  m.summary.min_at = -0.05;
  m.summary.post_contact_mean_error = 0.07;
  const auto f = summary_figures(ev, m);
  EXPECT_DOUBLE_EQ(f.at("window_mean_error"), 0.5);
  EXPECT_DOUBLE_EQ(f.at("min_mean_error"), 0.11);
  EXPECT_DOUBLE_EQ(f.at("min_at"), -0.05);
  EXPECT_DOUBLE_EQ(f.at("post_contact_mean_error"), 0.07);
  // pos < -r with >= 2 swipes: -0.3 (2) and -0.15 (4); -0.2 has one swipe.
  EXPECT_DOUBLE_EQ(f.at("pre_contact_prior_error"), 3.0);
  // |pos| <= r: -0.1, 0, 0.1 (the edges are inside).
  EXPECT_DOUBLE_EQ(f.at("window_prior_error"), 8.0);
  EXPECT_DOUBLE_EQ(f.at("filter_s"), 2.0);
  EXPECT_DOUBLE_EQ(f.at("updates_per_s"), 50.0);
  for (const char* k : {"window_mean_variance", "final_mean_error", "prior_mean_error", "pre_contact_mean_error",
                        "pre_contact_mean_variance"})
    EXPECT_TRUE(f.count(k)) << k;
  // Plus the 7 figures that need no feature (issue 10: StepSummary).
  for (const char* k : {"swipe_final_mean_error", "error_after_steps", "converged_fraction", "mean_steps_to_converge",
                        "mean_distance_to_converge", "step_mean_error", "step_mean_variance"})
    EXPECT_TRUE(f.count(k)) << k;
  EXPECT_EQ(f.size(), 20u);
  m.wall_s = 0.0;
  EXPECT_TRUE(std::isnan(summary_figures(ev, m).at("updates_per_s")));  // not measured, not 0
}

TEST(AggregateRuns, BinsAndFiguresAsStatsOverSeeds) {
  const std::vector<ExperimentRun> runs{
      run("bump", 1, {model("a", {bin(-0.05, 1.0, 4), bin(0.0, 9.0, 1), bin(0.05, 3.0, 4)}, 0.1),
                      model("b", {bin(0.0, 7.0, 4)}, 0.7)}),
      run("bump", 2, {model("a", {bin(-0.05, 3.0, 4), bin(0.0, 5.0, 3), bin(0.05, 5.0, 2)}, 0.3)}),
      run("snap", 1, {model("a", {bin(0.0, 2.0, 4)}, 0.2)}),
  };
  const auto agg = aggregate_runs(runs);
  ASSERT_EQ(agg.size(), 3u);  // bump/a, bump/b, snap/a: feature-major, models in the first run's order
  EXPECT_EQ(agg[0].feature, "bump");
  EXPECT_EQ(agg[0].model, "a");
  EXPECT_EQ(agg[1].model, "b");
  EXPECT_EQ(agg[2].feature, "snap");

  const auto& a = agg[0];
  ASSERT_EQ(a.curve.size(), 3u);
  EXPECT_NEAR(a.curve[0].position, -0.05, 1e-12);
  EXPECT_EQ(a.curve[0].error.n, 2u);
  EXPECT_DOUBLE_EQ(a.curve[0].error.mean, 2.0);
  EXPECT_DOUBLE_EQ(a.curve[0].error.sd, 1.0);
  // pos 0: run 1 had one swipe there (< 2), so only run 2 counts.
  EXPECT_EQ(a.curve[1].error.n, 1u);
  EXPECT_DOUBLE_EQ(a.curve[1].error.mean, 5.0);
  EXPECT_DOUBLE_EQ(a.curve[2].error.mean, 4.0);
  EXPECT_NEAR(a.figures.at("window_mean_error").mean, 0.2, 1e-12);
  EXPECT_NEAR(a.figures.at("window_mean_error").sd, 0.1, 1e-12);
  EXPECT_EQ(a.figures.at("window_mean_error").n, 2u);
  // Model b ran in seed 1 only.
  EXPECT_EQ(agg[1].figures.at("window_mean_error").n, 1u);
  EXPECT_DOUBLE_EQ(agg[1].figures.at("window_mean_error").mean, 0.7);

  ExperimentResult r;
  r.aggregates = agg;
  ASSERT_NE(r.find("bump", "b"), nullptr);
  EXPECT_EQ(r.find("bump", "b")->model, "b");
  EXPECT_EQ(r.find("snap", "b"), nullptr);
}

TEST(RunExperiment, RejectsAnEmptyConfiguration) {
  ExperimentConfig no_feature, no_seed, no_model;
  no_feature.features.clear();
  no_seed.seeds.clear();
  no_model.models.clear();
  EXPECT_THROW(run_experiment(no_feature), ConfigError);
  EXPECT_THROW(run_experiment(no_seed), ConfigError);
  EXPECT_THROW(run_experiment(no_model), ConfigError);
}

}  // namespace
}  // namespace hapticloc
