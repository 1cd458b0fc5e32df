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
