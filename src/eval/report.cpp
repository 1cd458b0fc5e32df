#include "hapticloc/eval/report.hpp"

#include <sys/utsname.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <sstream>
#include <thread>

#include "hapticloc/eval/findings.hpp"

namespace hapticloc {

namespace {

std::string fmt(const char* f, double v) { return format_value(f, v); }
std::string pm(const Stat& s, const char* f = "%.3f") { return format_stat(s, f); }
std::string figure(const ModelAggregate& a, const std::string& k, const char* f = "%.3f") {
  const auto it = a.figures.find(k);
  return it == a.figures.end() ? "–" : pm(it->second, f);
}
// Shortest round-trip form of a configuration value ("0.0004", not "4.000000e-04").
std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

std::vector<SvdAggregate> aggregate_svd(const std::vector<ExperimentRun>& runs) {
  std::vector<SvdAggregate> out;
  const std::pair<const char*, SvdSpectrum ExperimentRun::*> forms[] = {{"uncentred", &ExperimentRun::svd_uncentred},
                                                                        {"centred", &ExperimentRun::svd_centred},
                                                                        {"standardized", &ExperimentRun::svd_standardized}};
  for (const auto& f : features_of(runs))
    for (const auto& [form, member] : forms) {
      SvdAggregate a;
      a.feature = f;
      a.form = form;
      const ExperimentRun* first = nullptr;
      std::vector<std::vector<double>> norm;
      std::vector<double> rt, re;
      for (const auto& run : runs) {
        if (run.feature != f) continue;
        const auto& s = run.*member;
        if (s.values.size() == 0) continue;
        if (!first) first = &run;
        norm.resize(std::max(norm.size(), static_cast<std::size_t>(s.normalized.size())));
        for (Eigen::Index i = 0; i < s.normalized.size(); ++i) norm[static_cast<std::size_t>(i)].push_back(s.normalized(i));
        rt.push_back(static_cast<double>(s.rank_tol));
        re.push_back(static_cast<double>(s.rank_energy));
      }
      if (!first) continue;
      a.first_seed = first->seed;
      a.first_values = ((*first).*member).values;
      for (const auto& v : norm) a.normalized.push_back(stat_of(v));
      a.rank_tol = stat_of(rt);
      a.rank_energy = stat_of(re);
      out.push_back(std::move(a));
    }
  return out;
}

nlohmann::json evaluation_summary_json(const Evaluation& ev) {
  auto value = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  nlohmann::json j;
  j["feature"] = ev.feature;
  j["test_swipes"] = ev.test_swipes;
  j["wall_s"] = ev.wall_s;
  j["seed"] = ev.seed;
  if (ev.has_feature) {
    j["feature_center"] = {ev.feature_center.x, ev.feature_center.y};
    j["feature_radius"] = ev.feature_radius;
  } else {
    j["feature_center"] = nullptr;
    j["feature_radius"] = nullptr;
  }
  j["length_unit"] = "inch";
  j["after_steps"] = ev.after_steps;
  j["converge_threshold"] = ev.converge_threshold;
  // Which figures this summary holds, and why the others are absent (docs/evaluation.md).
  nlohmann::json held = {"step_curve", "distance_curve", "final_mean_error", "swipe_final_mean_error",
                         "error_after_steps", "converged_fraction", "mean_steps_to_converge",
                         "mean_distance_to_converge", "step_mean_error", "step_mean_variance", "prior_mean_error"};
  nlohmann::json absent = nlohmann::json::object();
  if (ev.has_feature) {
    for (const char* f : {"position_curve", "min_mean_error", "window_mean_error", "window_mean_variance",
                          "pre_contact_mean_error", "pre_contact_mean_variance", "post_contact_mean_error",
                          "pre_contact_prior_error", "window_prior_error"})
      held.push_back(f);
  } else {
    const std::string why = "no feature centre and radius in the log's or the map's sidecar";
    for (const char* f : {"position_curve", "min_mean_error", "min_at", "window_mean_error", "window_mean_variance",
                          "pre_contact_mean_error", "pre_contact_mean_variance", "post_contact_mean_error",
                          "pre_contact_prior_error", "window_prior_error"})
      absent[f] = why;
  }
  j["figures"] = {{"held", held}, {"absent", absent},
                  {"final_mean_error_from", ev.has_feature ? "position_curve" : "step_curve"}};
  j["models"] = nlohmann::json::object();
  for (const auto& m : ev.models) {
    nlohmann::json jm = nlohmann::json::object();
    for (const auto& [name, v] : summary_figures(ev, m)) jm[name] = value(v);
    jm["steps"] = m.steps;
    jm["skipped_rows"] = m.skipped_rows;
    jm["underflow_steps"] = m.underflow_steps;
    j["models"][m.model] = std::move(jm);
  }
  return j;
}

std::string format_value(const char* f, double v) {
  if (!std::isfinite(v)) return "–";
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string format_stat(const Stat& s, const char* f, bool bare_single) {
  if (s.n == 0) return "–";
  if (bare_single && s.n == 1) return format_value(f, s.mean);
  return format_value(f, s.mean) + " ± " + format_value(f, s.sd);
}

std::string evaluation_curve_csv(const Evaluation& ev, CurveKind kind) {
  const char* axis = kind == CurveKind::kPosition ? "position" : kind == CurveKind::kStep ? "step" : "distance";
  std::string out = std::string("model,") + axis + ",mean_error,mean_variance,prior_error,steps,swipes\n";
  char buf[256];
  for (const auto& m : ev.models)
    for (const auto& b : kind == CurveKind::kPosition ? m.curve : kind == CurveKind::kStep ? m.step_curve : m.distance_curve) {
      std::snprintf(buf, sizeof buf, ",%.4f,%.6g,%.6g,%.6g,%zu,%zu\n", b.position, b.mean_error, b.mean_variance,
                    b.mean_prior_error, b.count, b.swipes);
      out += m.model;
      out += buf;
    }
  return out;
}

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  char date[64];
  if (!::gmtime_r(&now, &tm) || std::strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", &tm) == 0) return "unknown";
  return date;
}

std::string machine_description() {
  utsname u{};
  std::string s = ::uname(&u) == 0 ? std::string(u.sysname) + " " + u.release + " " + u.machine : "unknown";
  return s + ", " + std::to_string(std::thread::hardware_concurrency()) + " hardware threads";
}

std::string render_results_markdown(const ExperimentResult& r, const ExperimentConfig& c, const ReportContext& ctx) {
  std::ostringstream md;
  std::string seeds;
  for (auto s : c.seeds) seeds += (seeds.empty() ? "" : ", ") + std::to_string(s);
  const FilterConfig& fc = c.evaluation.localizer.filter;
  const FilterConfig paper_filter;
  const bool paper = fc.particles == paper_filter.particles && fc.process_var == paper_filter.process_var &&
                     fc.inject_fraction == paper_filter.inject_fraction && c.evaluation.model.k == ModelConfig{}.k;
  md << "# Results: the paper's experiments on the simulated bump, snap and grommet\n\n"
     << "<!-- Generated by `" << ctx.command << "` (scripts/results.sh). Do not edit by hand. -->\n\n"
     << "Generated by `" << ctx.command << "` on " << ctx.date << ". Each (feature, seed): `sim::simulate` ("
     << c.sim.protocol.train_scans << " training scans, " << c.sim.protocol.test_swipes << " test swipes) → `HapticMap::build` → "
     << "`evaluate()` with every model (filter seed = the seed, " << fc.particles << " particles, Q = diag("
     << num(fc.process_var) << ") in², " << num(100 * fc.inject_fraction) << " % injection, k = "
     << c.evaluation.model.k << (paper ? ": the paper's defaults" : "") << ") → tactile SVD of the map. Figures are "
     << "the mean ± standard deviation over seeds (docs/evaluation.md defines them).\n\n"
     << "- seeds: " << seeds << "\n- machine: " << ctx.machine << "\n- wall time: " << fmt("%.1f", r.wall_s)
     << " s in total";
#ifdef NDEBUG
  md << " (optimized build)\n\n";
#else
  md << " (debug build: times are not representative)\n\n";
#endif

  md << "## Findings\n\n| # | feature | claim | criterion | measured | holds |\n|---|---|---|---|---|---|\n";
  for (const auto& f : paper_findings(r))
    md << "| " << f.id << " | " << f.feature << " | " << f.claim << " | " << f.criterion << " | " << f.numbers << " | "
       << (!f.computable ? "n/a" : f.holds ? "yes" : "**no**") << " |\n";

  md << "\n## Summary figures (inches, inches²; mean ± sd over seeds)\n\n"
     << "| feature | model | window error | pre-contact error | prior (pre-contact bins) | post-contact error | "
        "min error | min at | pre-contact variance | window variance | updates/s |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& a : r.aggregates)
    md << "| " << a.feature << " | " << a.model << " | " << figure(a, "window_mean_error") << " | "
       << figure(a, "pre_contact_mean_error") << " | " << figure(a, "pre_contact_prior_error") << " | "
       << figure(a, "post_contact_mean_error") << " | " << figure(a, "min_mean_error") << " | "
       << figure(a, "min_at", "%+.2f") << " | " << figure(a, "pre_contact_mean_variance", "%.4f") << " | "
       << figure(a, "window_mean_variance", "%.4f") << " | " << figure(a, "updates_per_s", "%.0f") << " |\n";

  md << "\n## Curves (every 0.1 in; mean L2 error in / mean particle variance in², mean over seeds)\n\n"
     << "Position along the swipe from the feature centre (negative: before the feature). Bins with fewer than half "
        "the test swipes are left out.\n";
  const std::vector<std::string> features = features_of(r.runs);
  for (const auto& f : features) {
    std::vector<const ModelAggregate*> ms;
    for (const auto& a : r.aggregates)
      if (a.feature == f) ms.push_back(&a);
    if (ms.empty()) continue;
    md << "\n### " << f << "\n\n| pos | prior error |";
    for (const auto* m : ms) md << " " << m->model << " |";
    md << "\n|---|---|";
    for (std::size_t i = 0; i < ms.size(); ++i) md << "---|";
    md << "\n";
    for (const auto& b : ms.front()->curve) {
      const double tenth = b.position / 0.1;
      if (std::abs(tenth - std::round(tenth)) > 1e-6) continue;
      md << "| " << fmt("%+.1f", b.position) << " | " << fmt("%.3f", b.prior_error.mean) << " |";
      for (const auto* m : ms) {
        const AggregateBin* hit = nullptr;
        for (const auto& x : m->curve)
          if (std::abs(x.position - b.position) < 1e-9) hit = &x;
        md << " " << (hit ? fmt("%.3f", hit->error.mean) + " / " + fmt("%.4f", hit->variance.mean) : "–") << " |";
      }
      md << "\n";
    }
  }

  if (c.svd) {
    md << "\n## Tactile SVD (Section III-D): sensor " << c.svd_config.sensor << ", " << c.svd_config.grid_step
       << " in grid, k = " << c.svd_config.k << "\n\n"
       << "Γ = the Eq. 6 kNN mean of the sensor's channels at every cell over the map's bounds. *Uncentred* is Γ as "
          "built; *centred* removes each channel's grid mean; *standardized* also scales each channel to unit norm: the "
          "paper's form (its σ² sum to its 7 channels, 7.000, and its σ_1²/7 = 0.54 rules out uncentred columns). Rank: "
          "σ_i > " << c.svd_config.rank_rel_tol
       << "·σ_1 (numerical) and the fewest σ holding " << 100 * c.svd_config.rank_energy
       << " % of Σσ² (energy). Values are for seed " << c.seeds.front()
       << "; σ/σ_1 is the mean over seeds. The paper (bump, middle fingertip, 7 channels): 1.9361, 1.2055, 1.0716, "
          "0.7418, 0.2446, 0.1883, 0.0664, i.e. σ/σ_1 = 1, 0.623, 0.553, 0.383, 0.126, 0.097, 0.034. Its absolute scale "
          "depends on the signal units and the cell count, so compare σ/σ_1.\n\n"
       << "| feature | Γ | σ (seed " << c.seeds.front() << ") | σ/σ_1 (mean over seeds) | rank (tol) | rank (energy) |\n"
       << "|---|---|---|---|---|---|\n";
    for (const auto& a : aggregate_svd(r.runs)) {
      std::string vals, nv;
      for (Eigen::Index i = 0; i < a.first_values.size(); ++i) vals += (i ? ", " : "") + fmt("%.4g", a.first_values(i));
      for (std::size_t i = 0; i < a.normalized.size(); ++i) nv += (i ? ", " : "") + fmt("%.4f", a.normalized[i].mean);
      md << "| " << a.feature << " | " << a.form << " | " << vals << " | " << nv << " | " << pm(a.rank_tol, "%.1f")
         << " | " << pm(a.rank_energy, "%.1f") << " |\n";
    }
    // The paper's form per seed, against its four-dominant shape (finding 6).
    md << "\nStandardized (the paper's form) per seed; four dominant = σ_4/σ_1 ≥ " << fmt("%.2f", FourDominantShape{}.fourth_min)
       << " and σ_5/σ_1 ≤ " << fmt("%.2f", FourDominantShape{}.fifth_max) << " (the paper: 0.383 and 0.126).\n\n"
       << "| feature | seed | σ/σ_1 | four dominant |\n|---|---|---|---|\n";
    for (const auto& run : r.runs) {
      const auto& s = run.svd_standardized.normalized;
      if (s.size() == 0) continue;
      std::string nv;
      for (Eigen::Index i = 0; i < s.size(); ++i) nv += (i ? " : " : "") + fmt("%.2f", s(i));
      md << "| " << run.feature << " | " << run.seed << " | " << nv << " | " << (four_dominant(s) ? "yes" : "no")
         << " |\n";
    }
  }
  md << "\n## Runs\n\n| feature | seed | training rows | test swipes | wall s |\n|---|---|---|---|---|\n";
  for (const auto& run : r.runs)
    md << "| " << run.feature << " | " << run.seed << " | " << run.train_rows << " | " << run.evaluation.test_swipes
       << " | " << fmt("%.1f", run.wall_s) << " |\n";
  return md.str();
}

std::string splice_section(const std::string& doc, const std::string& section, const std::string& begin,
                           const std::string& end) {
  const auto a = doc.find(begin);
  const auto e = a == std::string::npos ? std::string::npos : doc.find(end, a);
  if (a == std::string::npos || e == std::string::npos) {
    std::string out = doc;
    if (!out.empty() && out.back() != '\n') out += '\n';
    return out + (out.empty() ? "" : "\n") + section;
  }
  std::string tail = doc.substr(e + end.size());
  if (!tail.empty() && tail.front() == '\n') tail.erase(0, 1);
  return doc.substr(0, a) + section + tail;
}

std::string extract_section(const std::string& doc, const std::string& begin, const std::string& end) {
  const auto a = doc.find(begin);
  const auto e = a == std::string::npos ? std::string::npos : doc.find(end, a);
  if (a == std::string::npos || e == std::string::npos) return {};
  return doc.substr(a, e + end.size() - a) + "\n";
}

}  // namespace hapticloc
