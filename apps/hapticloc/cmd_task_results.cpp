// hapticloc task-results: both insertion tasks on day A and on drifted days B, with and without
// compensation (run_task_matrix), written as the "Tasks and drift" section of docs/results.md
// (replaced in place between its markers, appended if absent).
#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include "commands.hpp"
#include "hapticloc/core/error.hpp"
#include "hapticloc/eval/report.hpp"
#include "hapticloc/eval/task_report.hpp"
#include "hapticloc/io/atomic_file.hpp"
#include "options.hpp"

namespace hapticloc::cli {

void add_task_results(CLI::App& app) {
  struct Args {
    std::string out = "docs/results.md";
    std::size_t trials = 100, jobs = 0;
    std::uint64_t seed = 1;
  };
  auto args = std::make_shared<Args>();
  auto* sub = app.add_subcommand("task-results", "Run both tasks on day A and drifted days B; write the section of docs/results.md");
  sub->add_option("--out", args->out, "Markdown file whose task section is replaced (or appended)")->capture_default_str();
  add_count(sub, "--trials", args->trials, 1, 1000000, "Trials per row");
  add_seed(sub, "--seed", args->seed, "Run seed");
  add_count(sub, "--jobs", args->jobs, 0, 1024, "Parallel trials (0: all cores)");
  sub->callback([args] {
    TaskMatrixConfig mc;
    mc.trials = args->trials;
    mc.seed = args->seed;
    mc.jobs = args->jobs;
    Progress progress("task-results");
    mc.progress = [&progress](std::size_t d, std::size_t t, const std::string& what) { progress.update(d, t, what); };
    const auto runs = run_task_matrix(mc);
    progress.finish();
    const std::string doc = read_document(args->out);
    const std::string command = "hapticloc task-results --trials " + std::to_string(args->trials) + " --seed " +
                                std::to_string(args->seed);
    const auto parent = std::filesystem::path(args->out).parent_path();
    if (!parent.empty()) make_output_directory(parent.string());
    AtomicFile f(args->out);
    f.stream() << splice_section(doc, render_task_section(runs, mc, command, utc_now()), kTaskSectionBegin, kTaskSectionEnd);
    f.commit();
    std::printf("hapticloc task-results: %zu rows -> %s\n", runs.size(), args->out.c_str());
  });
}

}  // namespace hapticloc::cli
