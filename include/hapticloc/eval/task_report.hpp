#pragma once
// Output of `hapticloc task` (docs/tasks.md): DIR/summary.json, DIR/trials.csv, DIR/sweep.csv.
// Pure functions of a TaskResult, tested directly.
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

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

namespace hapticloc {

/// One cell of the tasks-and-drift table of docs/results.md.
struct TaskMatrixRun {
  std::string task;
  double drift = 0;
  Compensation compensate = Compensation::kNone;
  TaskResult result;
};

struct TaskMatrixConfig {
  std::vector<std::string> tasks = task_names();
  std::size_t trials = 100;
  std::uint64_t seed = 1;
  std::vector<double> drift_levels{0.1, 0.25, 0.5, 1.0};        ///< uncompensated runs (the degradation)
  std::vector<double> compensated_levels{1.0, 2.0};        ///< rezero and online runs
  std::size_t jobs = 0;
  /// (runs done, runs total, what runs now).
  std::function<void(std::size_t, std::size_t, const std::string&)> progress;
};

/// Per task: simulate the training day (seed), build the map once, run the trials on day A and on
/// each day B (drift drawn from sim::drift_seed(seed)). Reproducible from the seed.
std::vector<TaskMatrixRun> run_task_matrix(const TaskMatrixConfig& config);

/// The "Tasks and drift" section (markdown, between the markers below), with the command and date.
std::string render_task_section(const std::vector<TaskMatrixRun>& runs, const TaskMatrixConfig& config,
                                const std::string& command, const std::string& date);
inline constexpr const char* kTaskSectionBegin = "<!-- hapticloc task-results: begin -->";
inline constexpr const char* kTaskSectionEnd = "<!-- hapticloc task-results: end -->";

}  // namespace hapticloc
