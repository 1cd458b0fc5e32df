#pragma once
// Output of `hapticloc task` (docs/tasks.md): DIR/summary.json, DIR/trials.csv, DIR/sweep.csv.
// Pure functions of a TaskResult, tested directly.
#include <nlohmann/json.hpp>
#include <string>

#include "hapticloc/eval/insertion_task.hpp"

namespace hapticloc {

/// One summary at one threshold: success_rate, ci95 [lo, hi], failures by cause, median/p90 of
/// swipes, steps, seconds to stop and error at the act, coverage95 (NaN as null).
nlohmann::json task_summary_json(const TaskSummary& s);
/// summary.json: task, model, seed, trials, tolerance, particles, the primary threshold's figures at
/// top level, `sweep` = one object per threshold, and `extra` (caller's provenance, e.g. drift).
nlohmann::json task_result_json(const TaskResult& r, const nlohmann::json& extra = nlohmann::json::object());
/// trials.csv at the primary threshold: trial, offset_x, offset_y, outcome, swipes, steps, seconds,
/// error, trace, ess, mahalanobis2, inside95, est_x, est_y, true_x, true_y.
std::string task_trials_csv(const TaskResult& r);
/// sweep.csv: threshold, success_rate, ci95_lo, ci95_hi, confident_wrong, out_of_swipes,
/// seconds_median, seconds_p90, steps_median, error_median, coverage95 (the time/success trade-off).
std::string task_sweep_csv(const TaskResult& r);

}  // namespace hapticloc
