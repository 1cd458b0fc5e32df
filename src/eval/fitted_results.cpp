#include "hapticloc/eval/fitted_results.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>
#include <tuple>

#include "hapticloc/core/error.hpp"
#include "hapticloc/eval/findings.hpp"
#include "hapticloc/eval/report.hpp"
#include "hapticloc/io/sidecar.hpp"
#include "hapticloc/sim/swipe_simulator.hpp"

namespace hapticloc {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string fmt(const char* f, double v) { return format_value(f, v); }
std::string pm(const Stat& s, const char* f) { return format_stat(s, f, true); }

const Stat* figure_of(const ExperimentResult& r, const std::string& feature, const std::string& model,
                      const std::string& key) {
  const auto* a = r.find(feature, model);
  if (!a) return nullptr;
  const auto it = a->figures.find(key);
  return it == a->figures.end() ? nullptr : &it->second;
}

// "default → fitted" of one summary figure.
std::string side_by_side(const FittedExperimentResult& r, const std::string& feature, const std::string& model,
                         const std::string& key, const char* f) {
  const Stat* d = figure_of(r.defaults, feature, model, key);
  const Stat* x = figure_of(r.fitted, feature, model, key);
  return (d ? pm(*d, f) : "–") + " → " + (x ? pm(*x, f) : "–");
}

std::string holds(const Finding& f) { return !f.computable ? "n/a" : f.holds ? "yes" : "**no**"; }

// A fitted value in the corpus's unit: areas (Sigma_x, Q) are stored in in^2, everything else is
// unitless or in channel units.
bool is_area(const std::string& name) { return name == "gmm_sigma_x" || name == "process_var"; }
std::string shown(const std::string& name, double v, double inches_per_unit, const std::string& unit) {
  if (name == "gmm_sigma_t_per_channel") return v != 0 ? "per channel" : "shared";
  if (is_area(name)) return fmt("%.4g", v / (inches_per_unit * inches_per_unit)) + " " + unit + "²";
  return fmt("%.4g", v);
}
bool is_error(const FittedParameter& p) { return p.criterion.find("error") != std::string::npos; }
std::string score_of(const FittedParameter& p, double v, double inches_per_unit, const std::string& unit) {
  return is_error(p) ? fmt("%.4f", v / inches_per_unit) + " " + unit : fmt("%.2f", v);
}

// One row per (model, group, parameter) of the records, with the values of every record (seed).
void fitted_values_table(std::ostringstream& md, const std::string& what, const std::vector<const FitRecord*>& recs,
                         double inches_per_unit, const std::string& unit) {
  struct Key {
    std::string model, group, name;
    bool operator<(const Key& o) const {
      return std::tie(model, group, name) < std::tie(o.model, o.group, o.name);
    }
  };
  std::vector<Key> order;
  std::set<Key> seen;
  for (const auto* r : recs)
    for (const auto& v : r->fitted.values)
      if (seen.insert({v.model, v.group, v.name}).second) order.push_back({v.model, v.group, v.name});
  std::string seeds;
  for (const auto* r : recs) seeds += (seeds.empty() ? "" : ", ") + std::to_string(r->seed);
  md << "| " << what << " | model | group | parameter | paper default | fitted (fit seed " << seeds
     << ") | criterion | held-out score: fitted / default |\n|---|---|---|---|---|---|---|---|\n";
  for (const auto& k : order) {
    std::string vals, scores, def, criterion;
    for (const auto* r : recs) {
      const FittedParameter* p = r->fitted.find(k.model, k.name, k.group);
      vals += std::string(vals.empty() ? "" : ", ") + (p ? shown(k.name, p->value, inches_per_unit, unit) : "–");
      if (!p) continue;
      def = shown(k.name, p->default_value, inches_per_unit, unit);
      criterion = p->criterion;
      scores += std::string(scores.empty() ? "" : "; ") + score_of(*p, p->score, inches_per_unit, unit) + " / " +
                score_of(*p, p->default_score, inches_per_unit, unit);
    }
    md << "| " << recs.front()->feature << " | `" << k.model << "` | " << (k.group.empty() ? "all" : k.group) << " | "
       << k.name << " | " << def << " | " << vals << " | " << criterion << " | " << scores << " |\n";
  }
}

}  // namespace

void apply_fitted_per_model(const FittedParameters& fitted, const std::vector<std::string>& models,
                            EvaluationConfig& base) {
  for (const auto& name : models) {
    ModelConfig mc = base.model;
    LocalizerOptions lo = base.localizer;
    if (!apply_fitted(fitted, name, mc, lo.filter).empty()) base.per_model[name] = {mc, lo};
  }
}

FittedExperimentResult run_fitted_experiment(const FittedExperimentConfig& config) {
  const ExperimentConfig& xc = config.experiment;
  if (xc.features.empty() && config.recordings.empty()) throw ConfigError("fit-results: no feature and no recording");
  if (xc.seeds.empty()) throw ConfigError("fit-results: no seed");
  if (xc.models.empty() && !xc.features.empty()) throw ConfigError("fit-results: no model");
  for (const auto& rec : config.recordings)
    if (rec.models.empty()) throw ConfigError("fit-results: recording '" + rec.label + "' names no model");
  const auto t0 = std::chrono::steady_clock::now();
  FittedExperimentResult res;
  const std::size_t total = xc.features.size() * xc.seeds.size() + config.recordings.size();
  std::size_t done = 0;
  auto say = [&](const std::string& what) {
    if (config.progress) config.progress(done, total, what);
  };
  // Progress callbacks of the fit and the evaluations, prefixed with what runs.
  auto fit_config = [&](const std::vector<std::string>& models, std::uint64_t seed, const std::string& label) {
    FitConfig fc = config.fit;
    fc.models = models;
    fc.filter.seed = seed;
    if (config.progress)
      fc.progress = [&, label](const std::string& what, std::size_t d, std::size_t t) {
        say(label + ": fit: " + what + " " + std::to_string(100 * d / std::max<std::size_t>(1, t)) + "%");
      };
    return fc;
  };
  auto eval_config = [&](const std::vector<std::string>& models, std::uint64_t seed, const std::string& label) {
    EvaluationConfig e = xc.evaluation;
    e.models = models;
    e.per_model.clear();
    e.localizer.filter.seed = seed;
    if (config.progress)
      e.progress = [&, label](std::size_t d, std::size_t t) {
        say(label + " " + std::to_string(100 * d / std::max<std::size_t>(1, t)) + "%");
      };
    return e;
  };

  for (const auto& feature : xc.features)
    for (const auto seed : xc.seeds) {
      const auto r0 = std::chrono::steady_clock::now();
      const std::string label = feature + " seed " + std::to_string(seed);
      say(label + ": simulate");
      sim::SimConfig sc = xc.sim;
      sc.feature = feature;
      const sim::SimulatedData data = sim::simulate(sc, seed);
      // The defaults' run exactly as run_experiment makes it: the same map and filter seed.
      say(label + ": train");
      const auto map = HapticMap::build(data.train, MapConfig{xc.evaluation.model.k});
      ExperimentRun d;
      d.feature = feature;
      d.seed = seed;
      d.train_rows = map->size();
      d.evaluation = evaluate(map, data.test, eval_config(xc.models, seed, label + ": evaluate (defaults)"));
      if (xc.svd) {
        // Γ (Section III-D) uses the SVD's own k on the same map: it does not depend on the fit.
        say(label + ": svd");
        const TactileSvd svd = tactile_svd(*map, xc.svd_config);
        d.svd_uncentred = svd.uncentred;
        d.svd_centred = svd.centred;
        d.svd_standardized = svd.standardized;
      }
      const double defaults_s = seconds_since(r0);
      const auto f0 = std::chrono::steady_clock::now();
      FitRecord rec;
      rec.feature = feature;
      rec.seed = seed;
      rec.fitted = fit_parameters(data.train, fit_config(xc.models, seed, label)).fitted;
      rec.fit_s = seconds_since(f0);
      // The fitted values change the models, not the map's pairs: the same map serves both.
      const auto e0 = std::chrono::steady_clock::now();
      EvaluationConfig e = eval_config(xc.models, seed, label + ": evaluate (fitted)");
      apply_fitted_per_model(rec.fitted, xc.models, e);
      ExperimentRun x = d;
      x.evaluation = evaluate(map, data.test, e);
      d.wall_s = defaults_s;
      x.wall_s = rec.fit_s + seconds_since(e0);
      res.defaults.runs.push_back(std::move(d));
      res.fitted.runs.push_back(std::move(x));
      res.fits.push_back(std::move(rec));
      ++done;
    }

  for (const auto& rec : config.recordings) {
    RealRecordingResult rr;
    rr.label = rec.label;
    rr.unit = rec.train.sidecar.unit;
    rr.inches_per_unit = inches_per_unit(rr.unit);
    rr.models = rec.models;
    rr.seeds = xc.seeds;
    say(rec.label + ": train");
    const auto map = HapticMap::build(rec.train, MapConfig{xc.evaluation.model.k});
    rr.train_rows = map->size();
    // One fit (as `hapticloc fit --seed <first seed>`), evaluated with every filter seed.
    const auto f0 = std::chrono::steady_clock::now();
    rr.fit.feature = rec.label;
    rr.fit.seed = xc.seeds.front();
    rr.fit.fitted = fit_parameters(rec.train, fit_config(rec.models, rr.fit.seed, rec.label)).fitted;
    rr.fit.fit_s = seconds_since(f0);
    for (const auto seed : xc.seeds) {
      const std::string label = rec.label + " seed " + std::to_string(seed);
      rr.defaults.push_back(evaluate(map, rec.test, eval_config(rec.models, seed, label + ": evaluate (defaults)")));
      EvaluationConfig e = eval_config(rec.models, seed, label + ": evaluate (fitted)");
      apply_fitted_per_model(rr.fit.fitted, rec.models, e);
      rr.fitted.push_back(evaluate(map, rec.test, e));
    }
    rr.test_swipes = rr.defaults.front().test_swipes;
    res.recordings.push_back(std::move(rr));
    ++done;
  }
  say("done");
  res.defaults.aggregates = aggregate_runs(res.defaults.runs);
  res.fitted.aggregates = aggregate_runs(res.fitted.runs);
  res.wall_s = seconds_since(t0);
  res.defaults.wall_s = res.fitted.wall_s = res.wall_s;
  return res;
}

std::string render_fitted_section(const FittedExperimentResult& r, const FittedExperimentConfig& c,
                                  const std::string& command, const std::string& date, const std::string& machine) {
  std::ostringstream md;
  const ExperimentConfig& xc = c.experiment;
  std::string seeds;
  for (auto s : xc.seeds) seeds += (seeds.empty() ? "" : ", ") + std::to_string(s);
  std::string models;
  for (const auto& m : xc.models) models += (models.empty() ? "" : ", ") + std::string("`") + m + "`";
  md << kFittedSectionBegin << "\n## Findings with fitted parameters (issue 10)\n\n"
     << "Generated by `" << command << "` on " << date << "; never edited by hand. ";
  const std::string folds = r.fits.empty() ? std::string() : r.fits.front().fitted.folds;
  if (!r.fits.empty()) {
    std::string list;
    for (const auto& m : xc.models) list += (list.empty() ? "" : ",") + m;
    md << "Each (feature, seed): the same simulated corpora, map and test scan as the sections above (`sim::simulate`, "
       << xc.sim.protocol.train_scans << " training scans, " << xc.sim.protocol.test_swipes
       << " test swipes; filter seed = the seed, " << xc.evaluation.localizer.filter.particles
       << " particles), evaluated once with the paper's defaults and once with the values `fit_parameters` chooses on "
       << "the training corpus alone, as `hapticloc fit --models " << list << " --seed <seed>` does (" << folds << ", "
       << c.fit.max_rows_per_fold << " rows, " << c.fit.max_swipes_per_fold << " swipes and " << c.fit.max_steps_per_fold
       << " filter steps per fold and candidate; docs/models.md, \"Fitting\"); each model (" << models
       << ") uses its own fitted values. The simulator is the same as for the defaults: nothing was tuned to make a "
       << "finding hold. Findings 5 and 6 (the tactile SVD, with its own k on the same map) do not depend on the fit. The "
       << "findings and figures are computed by the same code as the defaults' tables (`paper_findings`, "
       << "`summary_figures`).";
  }
  if (!r.recordings.empty())
    md << (r.fits.empty() ? "" : " ") << "Each real recording: fitted on its training corpus as `hapticloc fit` does, "
       << "its test log evaluated with the defaults and with the fitted values.";
  md << "\n\n"
     << "- seeds: " << seeds << "\n- machine: " << machine << "\n- wall time: " << fmt("%.1f", r.wall_s)
     << " s in total (fits, both evaluations, recordings)";
#ifdef NDEBUG
  md << " (optimized build)\n\n";
#else
  md << " (debug build: times are not representative)\n\n";
#endif

  const auto fd = paper_findings(r.defaults), ff = paper_findings(r.fitted);
  if (!r.fits.empty()) {
    // Plain statement first: which of the paper's findings do not reproduce with fitted values.
    std::string lost, never, gained;
    for (std::size_t i = 0; i < ff.size() && i < fd.size(); ++i) {
      const std::string name = "finding " + ff[i].id + ", " + ff[i].feature + ": " + ff[i].claim + " — fitted: " +
                               ff[i].numbers + "; defaults: " + fd[i].numbers;
      if (ff[i].computable && !ff[i].holds) (fd[i].holds ? lost : never) += "\n  - " + name;
      if (ff[i].computable && ff[i].holds && fd[i].computable && !fd[i].holds) gained += "\n  - " + name;
    }
    md << "**Findings of the paper that do not reproduce with fitted parameters** (they hold with the paper's defaults "
          "on the same runs):"
       << (lost.empty() ? " none." : lost) << "\n";
    if (!never.empty())
      md << "\n**Not reproduced with either** (they do not hold with the paper's defaults either):" << never << "\n";
    if (!gained.empty()) md << "\nHolds with fitted parameters but not with the defaults:" << gained << "\n";
    if (xc.seeds.size() == 1)
      md << "\nOne seed only: the spread over seeds is not measured here (the defaults' section above gives it, the "
            "± of its summary figures); a difference smaller than that spread decides nothing.\n";

    md << "\n### Findings: paper defaults vs fitted parameters\n\n"
       << "| # | feature | claim | criterion | measured (defaults) | holds | measured (fitted) | holds |\n"
       << "|---|---|---|---|---|---|---|---|\n";
    for (std::size_t i = 0; i < ff.size() && i < fd.size(); ++i)
      md << "| " << ff[i].id << " | " << ff[i].feature << " | " << ff[i].claim << " | " << ff[i].criterion << " | "
         << fd[i].numbers << " | " << holds(fd[i]) << " | " << ff[i].numbers << " | " << holds(ff[i]) << " |\n";

    md << "\n### Summary figures: paper defaults → fitted (inches, inches²; mean ± sd over seeds)\n\n"
       << "| feature | model | window error | pre-contact error | post-contact error | final error | min error | "
          "pre-contact variance | window variance | updates/s |\n|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& a : r.fitted.aggregates)
      md << "| " << a.feature << " | " << a.model << " | "
         << side_by_side(r, a.feature, a.model, "window_mean_error", "%.3f") << " | "
         << side_by_side(r, a.feature, a.model, "pre_contact_mean_error", "%.3f") << " | "
         << side_by_side(r, a.feature, a.model, "post_contact_mean_error", "%.3f") << " | "
         << side_by_side(r, a.feature, a.model, "final_mean_error", "%.3f") << " | "
         << side_by_side(r, a.feature, a.model, "min_mean_error", "%.3f") << " | "
         << side_by_side(r, a.feature, a.model, "pre_contact_mean_variance", "%.4f") << " | "
         << side_by_side(r, a.feature, a.model, "window_mean_variance", "%.4f") << " | "
         << side_by_side(r, a.feature, a.model, "updates_per_s", "%.0f") << " |\n";

    md << "\n### Fitted values (per model and sensor group; lengths in inches)\n\n"
       << "Every value `fit_parameters` chose, next to the paper's default (always a candidate), with the held-out "
          "score of its own sweep (log-likelihood: nats per row; filter error: second half of held-out swipes).\n\n";
    for (const auto& feature : features_of(r.fitted.runs)) {
      std::vector<const FitRecord*> recs;
      for (const auto& f : r.fits)
        if (f.feature == feature) recs.push_back(&f);
      fitted_values_table(md, "feature", recs, 1.0, "in");
      md << "\n";
    }
  }

  for (const auto& rr : r.recordings) {
    md << "\n### Real recording: " << rr.label << "\n\n"
       << "The map is built from the recording's training corpus (" << rr.train_rows << " pairs); the test log ("
       << rr.test_swipes << " swipes, no feature) is localized from the prior with each model, with the paper's "
       << "defaults and with the values fitted on the training corpus (one fit, " << rr.fit.fitted.folds << ", seed "
       << rr.fit.seed << ", " << fmt("%.1f", rr.fit.fit_s) << " s). Final mean error (the mean error after each swipe's last step, "
       << rr.unit << ") per filter seed:\n\n| model | seed | paper defaults | fitted |\n|---|---|---|---|\n";
    for (std::size_t m = 0; m < rr.models.size(); ++m) {
      std::vector<double> dv, fv;
      for (std::size_t s = 0; s < rr.seeds.size(); ++s) {
        const double d = summary_figures(rr.defaults[s], rr.defaults[s].models[m]).at("swipe_final_mean_error");
        const double f = summary_figures(rr.fitted[s], rr.fitted[s].models[m]).at("swipe_final_mean_error");
        dv.push_back(d / rr.inches_per_unit);
        fv.push_back(f / rr.inches_per_unit);
        md << "| `" << rr.models[m] << "` | " << rr.seeds[s] << " | " << fmt("%.2f", dv.back()) << " | "
           << fmt("%.2f", fv.back()) << " |\n";
      }
      if (rr.seeds.size() > 1)
        md << "| `" << rr.models[m] << "` | mean ± sd | " << pm(stat_of(dv), "%.2f") << " | " << pm(stat_of(fv), "%.2f")
           << " |\n";
    }
    md << "\n";
    fitted_values_table(md, "recording", {&rr.fit}, rr.inches_per_unit, rr.unit);
  }

  if (!r.fits.empty()) {
    md << "\n### Runs\n\n| feature | seed | training rows | defaults: train + evaluate + SVD s | fit s | fitted: "
          "fit + evaluate s |\n|---|---|---|---|---|---|\n";
    for (std::size_t i = 0; i < r.fits.size(); ++i)
      md << "| " << r.fits[i].feature << " | " << r.fits[i].seed << " | " << r.defaults.runs[i].train_rows << " | "
         << fmt("%.1f", r.defaults.runs[i].wall_s) << " | " << fmt("%.1f", r.fits[i].fit_s) << " | "
         << fmt("%.1f", r.fitted.runs[i].wall_s) << " |\n";
  }
  md << "\n" << kFittedSectionEnd << "\n";
  return md.str();
}

}  // namespace hapticloc
