#pragma once
// Each subcommand registers itself on the CLI11 app and runs through the library; no logic here
// beyond argument handling and printing.
#include <CLI/CLI.hpp>

namespace hapticloc::cli {

void add_simulate(CLI::App& app);
void add_train(CLI::App& app);
void add_fit(CLI::App& app);
void add_info(CLI::App& app);
void add_localize(CLI::App& app);
void add_evaluate(CLI::App& app);
void add_query(CLI::App& app);
void add_analyze(CLI::App& app);
void add_results(CLI::App& app);
void add_bench(CLI::App& app);
void add_task(CLI::App& app);
void add_task_results(CLI::App& app);
void add_fit_results(CLI::App& app);
void add_report(CLI::App& app);

}  // namespace hapticloc::cli
