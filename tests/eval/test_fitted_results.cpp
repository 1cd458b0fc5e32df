// Issue 10, "docs/results.md reports what holds with fitted parameters": run_fitted_experiment on a
// tiny simulated corpus (1 seed, 2 models, a small fit budget): its fit is fit_parameters' on the same
// training corpus, the fitted evaluation uses those values (and differs from the defaults'), the
// defaults' evaluation is run_experiment's, a recording is fitted and evaluated in its own unit, and the
// section is written between its markers and replaced in place.
#include "hapticloc/eval/fitted_results.hpp"
#include "hapticloc/eval/report.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "hapticloc/core/error.hpp"
#include "hapticloc/sim/swipe_simulator.hpp"

namespace hapticloc {
namespace {

std::size_t count_of(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (auto p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

FittedExperimentConfig tiny() {
  FittedExperimentConfig c;
  c.experiment.features = {"bump"};
  c.experiment.seeds = {3};
  c.experiment.models = {"proprio", "proprio+tactile"};
  c.experiment.sim.protocol.train_scans = 3;
  c.experiment.sim.protocol.test_swipes = 4;
  c.experiment.svd = false;
  c.experiment.evaluation.threads = 2;
  c.fit.max_rows_per_fold = 60;
  c.fit.max_swipes_per_fold = 2;
  c.fit.max_steps_per_fold = 120;
  c.fit.threads = 2;
  return c;
}

struct Tiny {
  FittedExperimentConfig config = tiny();
  FittedExperimentResult result = run_fitted_experiment(config);
};
const Tiny& shared() {
  static const Tiny t;
  return t;
}

TEST(FittedResults, FitIsFitParametersOnTheSameTrainingCorpus) {
  const auto& t = shared();
  ASSERT_EQ(t.result.fits.size(), 1u);
  const FitRecord& rec = t.result.fits.front();
  EXPECT_EQ(rec.feature, "bump");
  EXPECT_EQ(rec.seed, 3u);
  sim::SimConfig sc = t.config.experiment.sim;
  sc.feature = "bump";
  FitConfig fc = t.config.fit;
  fc.models = t.config.experiment.models;
  fc.filter.seed = 3;
  const FitResult direct = fit_parameters(sim::simulate(sc, 3).train, fc);
  ASSERT_EQ(rec.fitted.values.size(), direct.fitted.values.size());
  ASSERT_FALSE(direct.fitted.values.empty());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < direct.fitted.values.size(); ++i) {
    const auto& a = rec.fitted.values[i];
    const auto& b = direct.fitted.values[i];
    EXPECT_EQ(a.model, b.model);
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.group, b.group);
    EXPECT_EQ(a.value, b.value) << a.model << " " << a.name;
    if (a.value != a.default_value) ++differ;
  }
  // A corpus of 3 scans is not the paper's: some value is not the paper's default.
  EXPECT_GT(differ, 0u);
}

TEST(FittedResults, DefaultsAreRunExperimentsAndFittedEvaluationUsesTheFit) {
  const auto& t = shared();
  const ExperimentResult plain = run_experiment(t.config.experiment);
  ASSERT_EQ(plain.runs.size(), 1u);
  ASSERT_EQ(t.result.defaults.runs.size(), 1u);
  ASSERT_EQ(t.result.fitted.runs.size(), 1u);
  const auto& pe = plain.runs[0].evaluation;
  const auto& de = t.result.defaults.runs[0].evaluation;
  const auto& fe = t.result.fitted.runs[0].evaluation;
  ASSERT_EQ(de.models.size(), 2u);
  ASSERT_EQ(fe.models.size(), 2u);
  for (std::size_t m = 0; m < 2; ++m) {
    EXPECT_EQ(summary_figures(pe, pe.models[m]).at("final_mean_error"),
              summary_figures(de, de.models[m]).at("final_mean_error"));
    EXPECT_EQ(pe.models[m].summary.window_mean_error, de.models[m].summary.window_mean_error);
  }
  // The fitted run is the defaults' evaluation with apply_fitted's per-model configurations.
  EvaluationConfig e = t.config.experiment.evaluation;
  e.models = t.config.experiment.models;
  e.localizer.filter.seed = 3;
  apply_fitted_per_model(t.result.fits[0].fitted, e.models, e);
  EXPECT_FALSE(e.per_model.empty());
  sim::SimConfig sc = t.config.experiment.sim;
  sc.feature = "bump";
  const auto data = sim::simulate(sc, 3);
  const Evaluation again = evaluate(HapticMap::build(data.train, MapConfig{30}), data.test, e);
  bool changed = false;
  for (std::size_t m = 0; m < 2; ++m) {
    EXPECT_EQ(again.models[m].summary.window_mean_error, fe.models[m].summary.window_mean_error);
    changed = changed || fe.models[m].step_curve.front().mean_error != de.models[m].step_curve.front().mean_error ||
              fe.models[m].summary.final_mean_error != de.models[m].summary.final_mean_error;
  }
  EXPECT_TRUE(changed);  // the fitted values reached the filter
  // Aggregated by the defaults' code: one aggregate per model in both.
  EXPECT_EQ(t.result.fitted.aggregates.size(), 2u);
  EXPECT_NE(t.result.fitted.find("bump", "proprio+tactile"), nullptr);
}

TEST(FittedResults, SectionCarriesTheFittedValuesAndIsReplacedInPlace) {
  const auto& t = shared();
  const std::string section = render_fitted_section(t.result, t.config, "hapticloc fit-results --seeds 3", "DATE", "M");
  EXPECT_EQ(section.rfind(kFittedSectionBegin, 0), 0u);
  EXPECT_NE(section.find(kFittedSectionEnd), std::string::npos);
  EXPECT_NE(section.find("## Findings with fitted parameters"), std::string::npos);
  EXPECT_NE(section.find("Findings of the paper that do not reproduce with fitted parameters"), std::string::npos);
  EXPECT_NE(section.find("| 1 | bump | Tactile data helps (Fig. 9)"), std::string::npos);
  // Every fitted value appears in its row, as fitted (k, floor, Q, re-draw of both models).
  for (const auto& v : t.result.fits[0].fitted.values) {
    char b[64];
    if (v.name == "process_var")
      std::snprintf(b, sizeof b, "| %s | %.4g in² |", v.name.c_str(), v.default_value);
    else
      std::snprintf(b, sizeof b, "| %s | %.4g |", v.name.c_str(), v.default_value);
    char val[32];
    std::snprintf(val, sizeof val, "%.4g", v.value);
    const std::string row = "| bump | `" + v.model + "` | " + (v.group.empty() ? "all" : v.group) + " " + b + " " + val;
    EXPECT_NE(section.find(row), std::string::npos) << row;
  }

  const std::string before = "# Results\n\nthe defaults' tables\n\n<!-- hapticloc task-results: begin -->\ntasks\n"
                             "<!-- hapticloc task-results: end -->\n";
  const std::string once = splice_section(before, section, kFittedSectionBegin, kFittedSectionEnd);
  EXPECT_EQ(once.rfind(before, 0), 0u);  // appended after what was there
  EXPECT_EQ(count_of(once, kFittedSectionBegin), 1u);
  const std::string twice = splice_section(once, section, kFittedSectionBegin, kFittedSectionEnd);
  EXPECT_EQ(twice, once);  // a rerun replaces the section, it does not add one
  const std::string other = splice_section(once, std::string(kFittedSectionBegin) + "\nnew\n" + kFittedSectionEnd + "\n",
                                           kFittedSectionBegin, kFittedSectionEnd);
  EXPECT_EQ(count_of(other, kFittedSectionBegin), 1u);
  EXPECT_EQ(other.find("Tactile data helps"), std::string::npos);
  EXPECT_EQ(other, before + "\n" + kFittedSectionBegin + "\nnew\n" + kFittedSectionEnd + "\n");
}

TEST(FittedResults, RecordingIsFittedAndReportedInItsOwnUnit) {
  // A simulated corpus written in millimetres stands in for a recording: lengths are inches inside.
  FittedExperimentConfig c = tiny();
  c.experiment.features.clear();
  sim::SimConfig sc = c.experiment.sim;
  sc.feature = "snap";
  const auto data = sim::simulate(sc, 5);
  RealRecording rec;
  rec.label = "a test recording";
  rec.train = data.train;
  rec.test = data.test;
  rec.train.sidecar.unit = rec.test.sidecar.unit = "mm";
  rec.models = {"tactile"};
  c.recordings.push_back(rec);
  const FittedExperimentResult r = run_fitted_experiment(c);
  EXPECT_TRUE(r.fits.empty());
  ASSERT_EQ(r.recordings.size(), 1u);
  const auto& rr = r.recordings[0];
  EXPECT_EQ(rr.unit, "mm");
  EXPECT_DOUBLE_EQ(rr.inches_per_unit, 1 / 25.4);
  ASSERT_EQ(rr.defaults.size(), 1u);
  ASSERT_EQ(rr.fitted.size(), 1u);
  EXPECT_FALSE(rr.fit.fitted.values.empty());
  const double d = summary_figures(rr.defaults[0], rr.defaults[0].models[0]).at("swipe_final_mean_error");
  EXPECT_TRUE(std::isfinite(d));
  const std::string s = render_fitted_section(r, c, "cmd", "DATE", "M");
  EXPECT_NE(s.find("### Real recording: a test recording"), std::string::npos);
  char b[64];
  std::snprintf(b, sizeof b, "| `tactile` | 3 | %.2f |", d * 25.4);  // inches -> mm
  EXPECT_NE(s.find(b), std::string::npos) << b << "\n" << s;
  EXPECT_EQ(s.find("### Findings: paper defaults"), std::string::npos);  // no simulated run, no findings table

  FittedExperimentConfig bad = tiny();
  bad.recordings.push_back(rec);
  bad.recordings.back().models.clear();
  EXPECT_THROW(run_fitted_experiment(bad), ConfigError);
}

}  // namespace
}  // namespace hapticloc
