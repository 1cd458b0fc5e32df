#include "hapticloc/eval/task_report.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace hapticloc {

namespace {
nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }
std::string fmt(double v) {
  if (!std::isfinite(v)) return "";
  char b[64];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}
}  // namespace

nlohmann::json task_summary_json(const TaskSummary& s) {
  return {{"threshold", s.threshold},
          {"trials", s.trials},
          {"successes", s.successes},
          {"success_rate", num(s.success_rate)},
          {"ci95", {num(s.ci95_lo), num(s.ci95_hi)}},
          {"failures", {{"confident_wrong", s.confident_wrong}, {"out_of_swipes", s.out_of_swipes}}},
          {"acted", s.acted},
          {"swipes", {{"median", num(s.swipes_median)}, {"p90", num(s.swipes_p90)}}},
          {"steps", {{"median", num(s.steps_median)}, {"p90", num(s.steps_p90)}}},
          {"seconds_to_stop", {{"median", num(s.seconds_median)}, {"p90", num(s.seconds_p90)}}},
          {"error_at_act", {{"median", num(s.error_median)}, {"p90", num(s.error_p90)}}},
          {"coverage95", num(s.coverage95)}};
}

nlohmann::json task_result_json(const TaskResult& r, const nlohmann::json& extra) {
  nlohmann::json j = task_summary_json(r.summaries.at(0));
  j["task"] = r.config.task.name;
  j["feature"] = r.config.task.feature;
  j["tolerance"] = r.config.task.tolerance;
  j["model"] = r.config.model;
  j["seed"] = r.config.seed;
  j["particles"] = r.config.filter.particles;
  j["max_swipes"] = r.config.max_swipes;
  j["prior_half_width"] = r.config.prior_half_width;
  j["likelihood_power"] = r.config.likelihood_power;
  j["act_confidence"] = r.config.act_confidence;
  j["min_ess_fraction"] = r.config.min_ess_fraction;
  j["wall_s"] = r.wall_s;
  j["sweep"] = nlohmann::json::array();
  for (const auto& s : r.summaries) j["sweep"].push_back(task_summary_json(s));
  for (const auto& [k, v] : extra.items()) j[k] = v;
  return j;
}

std::string task_trials_csv(const TaskResult& r) {
  std::ostringstream os;
  os << "trial,offset_x,offset_y,outcome,swipes,steps,seconds,error,trace,ess,mahalanobis2,inside95,est_x,est_y,true_x,true_y\n";
  for (const auto& t : r.trials) {
    const TrialAct& a = t.acts.at(0);
    os << t.index << ',' << fmt(t.offset.x) << ',' << fmt(t.offset.y) << ',' << outcome_name(a.outcome) << ','
       << a.swipes << ',' << a.steps << ',' << fmt(a.seconds) << ',' << fmt(a.error) << ',' << fmt(a.trace) << ',' << fmt(a.ess) << ','
       << fmt(a.mahalanobis2) << ',' << (a.inside95 ? 1 : 0) << ',' << fmt(a.estimate.x) << ',' << fmt(a.estimate.y)
       << ',' << fmt(a.truth.x) << ',' << fmt(a.truth.y) << '\n';
  }
  return os.str();
}

std::string task_sweep_csv(const TaskResult& r) {
  std::ostringstream os;
  os << "threshold,success_rate,ci95_lo,ci95_hi,confident_wrong,out_of_swipes,seconds_median,seconds_p90,steps_median,"
        "error_median,coverage95\n";
  for (const auto& s : r.summaries)
    os << fmt(s.threshold) << ',' << fmt(s.success_rate) << ',' << fmt(s.ci95_lo) << ',' << fmt(s.ci95_hi) << ','
       << s.confident_wrong << ',' << s.out_of_swipes << ',' << fmt(s.seconds_median) << ',' << fmt(s.seconds_p90) << ','
       << fmt(s.steps_median) << ',' << fmt(s.error_median) << ',' << fmt(s.coverage95) << '\n';
  return os.str();
}

}  // namespace hapticloc

namespace hapticloc {

std::vector<TaskMatrixRun> run_task_matrix(const TaskMatrixConfig& mc) {
  struct Cell {
    double drift;
    Compensation comp;
  };
  std::vector<Cell> cells{{0.0, Compensation::kNone}};
  for (double d : mc.drift_levels) cells.push_back({d, Compensation::kNone});
  for (double d : mc.compensated_levels) {
    cells.push_back({d, Compensation::kRezero});
    cells.push_back({d, Compensation::kOnline});
  }
  std::vector<TaskMatrixRun> out;
  const std::size_t total = mc.tasks.size() * cells.size();
  for (const auto& name : mc.tasks) {
    TaskConfig cfg;
    cfg.task = task_by_name(name);
    cfg.trials = mc.trials;
    cfg.seed = mc.seed;
    cfg.jobs = mc.jobs;
    sim::SimConfig sc;
    sc.feature = cfg.task.feature;
    const sim::SwipeSimulator day_a(sc, mc.seed);
    const auto map = HapticMap::build(day_a.training_corpus());
    cfg.model_config.k = map->config().k;
    for (const Cell& c : cells) {
      char what[128];
      std::snprintf(what, sizeof what, "%s D=%g %s", name.c_str(), c.drift, compensation_name(c.comp));
      if (mc.progress) mc.progress(out.size(), total, what);
      sim::SimConfig sb = sc;
      sb.drift.level = c.drift;
      sb.drift.seed = sim::drift_seed(mc.seed);
      const sim::SwipeSimulator day_b(sb, mc.seed);
      TaskConfig tc = cfg;
      tc.compensate = c.comp;
      out.push_back({name, c.drift, c.comp, run_trials(map, c.drift > 0 ? day_b : day_a, tc)});
    }
  }
  if (mc.progress) mc.progress(out.size(), total, "done");
  return out;
}

std::string render_task_section(const std::vector<TaskMatrixRun>& runs, const TaskMatrixConfig& mc,
                                const std::string& command, const std::string& date) {
  std::ostringstream os;
  char b[512];
  os << kTaskSectionBegin << "\n## Tasks and drift (Section IV-B; docs/tasks.md)\n\n";
  os << "Generated by `" << command << "` on " << date << "; never edited by hand. Each row: " << mc.trials
     << " trials at seed " << mc.seed << ", model `" << TaskConfig{}.model << "`, "
     << task_filter_defaults().particles << " particles, likelihood power " << TaskConfig{}.likelihood_power
     << ", stopping threshold tolerance^2 / ln(1 / (1 - " << TaskConfig{}.act_confidence
     << ")) (act once P(error < tolerance) reaches " << TaskConfig{}.act_confidence << " under the filter's covariance)"
     << ", at most " << TaskConfig{}.max_swipes << " swipes; the map is trained on day A (D = 0), the trials run on "
     << "day B (drift D, docs/simulator.md). Success: error at the act below the task's tolerance. coverage95: "
        "fraction of acts with the true state inside the filter's 95 % ellipse.\n\n";
  os << "| task | D | compensation | threshold (in^2) | success | 95 % CI | confident wrong | out of swipes | "
        "median / p90 s to act | median / p90 error (in) | median swipes | coverage95 |\n";
  os << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : runs) {
    const TaskSummary& s = r.result.summaries.at(0);
    std::snprintf(b, sizeof b, "| %s | %g | %s | %g | %.1f %% (%zu/%zu) | %.1f-%.1f %% | %zu | %zu | %.2f / %.2f | %.3f / %.3f | %g | %.1f %% |\n",
                  r.task.c_str(), r.drift, compensation_name(r.compensate), s.threshold, 100 * s.success_rate, s.successes,
                  s.trials, 100 * s.ci95_lo, 100 * s.ci95_hi, s.confident_wrong, s.out_of_swipes, s.seconds_median,
                  s.seconds_p90, s.error_median, s.error_p90, s.swipes_median, 100 * s.coverage95);
    os << b;
  }
  // Degradation and recovery at D = 1, per task.
  os << "\nAt D = 1 (a different day), per task: success on day A, uncompensated, re-zeroed, online.\n\n";
  os << "| task | day A | D = 1 none | D = 1 rezero | D = 1 online |\n|---|---|---|---|---|\n";
  for (const auto& name : mc.tasks) {
    auto find = [&](double d, Compensation c) -> const TaskSummary* {
      for (const auto& r : runs)
        if (r.task == name && r.drift == d && r.compensate == c) return &r.result.summaries.at(0);
      return nullptr;
    };
    auto cell = [&](const TaskSummary* s) {
      if (!s) return std::string("-");
      std::snprintf(b, sizeof b, "%.1f %%", 100 * s->success_rate);
      return std::string(b);
    };
    os << "| " << name << " | " << cell(find(0, Compensation::kNone)) << " | " << cell(find(1, Compensation::kNone))
       << " | " << cell(find(1, Compensation::kRezero)) << " | " << cell(find(1, Compensation::kOnline)) << " |\n";
  }
  os << "\n" << kTaskSectionEnd << "\n";
  return os.str();
}

}  // namespace hapticloc
