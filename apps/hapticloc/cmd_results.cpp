// hapticloc results: reruns the paper's experiments (run_experiment: simulate -> train -> evaluate ->
// SVD for bump, snap and grommet over several seeds, in process) and writes docs/results.md
// (render_results_markdown).
#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include "commands.hpp"
#include "hapticloc/core/error.hpp"
#include "hapticloc/eval/fitted_results.hpp"
#include "hapticloc/eval/report.hpp"
#include "hapticloc/eval/task_report.hpp"
#include "hapticloc/io/atomic_file.hpp"
#include "options.hpp"

namespace hapticloc::cli {

void add_results(CLI::App& app) {
  struct Args {
    std::string seeds = "1,2,3", out = "docs/results.md", work, features = "bump,snap,grommet", models;
    std::size_t threads = 0;
  };
  auto args = std::make_shared<Args>();
  auto* sub = app.add_subcommand("results", "Rerun the paper's experiments over seeds and regenerate docs/results.md");
  sub->add_option("--seeds", args->seeds, "Run seeds, e.g. 1,2,3 or 1-10")->capture_default_str();
  sub->add_option("--out", args->out, "Markdown file to write")->capture_default_str();
  sub->add_option("--work", args->work, "Also keep each run's train/test corpora under WORK/<feature>/seed<k>/");
  sub->add_option("--features", args->features, "Comma-separated features")->capture_default_str();
  std::string models;
  for (const auto& n : paper_models()) models += (models.empty() ? "" : ",") + n;
  args->models = models;
  sub->add_option("--models", args->models, "Comma-separated models")->capture_default_str();
  add_count(sub, "--threads", args->threads, 0, 1024, "Worker threads per evaluation (0: all cores)");
  sub->callback([args] {
    ExperimentConfig cfg;
    cfg.seeds = parse_seed_list("--seeds", args->seeds);
    cfg.features = split_list(args->features);
    cfg.models = split_list(args->models);
    cfg.work_dir = args->work;
    cfg.evaluation.threads = args->threads;
    const bool tty = ::isatty(STDERR_FILENO) == 1;
    if (tty)
      cfg.progress = [](const std::string& f, std::uint64_t seed, const std::string& stage, std::size_t done,
                        std::size_t total) {
        std::fprintf(stderr, "\r\033[Kresults: run %zu/%zu: %s seed %llu: %s", done + 1, total, f.c_str(),
                     static_cast<unsigned long long>(seed), stage.c_str());
        std::fflush(stderr);
      };
    const std::string before = read_document(args->out);  // before the work: an unreadable file fails now
    const ExperimentResult r = run_experiment(cfg);
    if (tty) std::fprintf(stderr, "\n");
    std::string command = "hapticloc results --seeds " + args->seeds;
    if (args->features != "bump,snap,grommet") command += " --features " + args->features;
    const auto parent = std::filesystem::path(args->out).parent_path();
    if (!parent.empty()) make_output_directory(parent.string());
    AtomicFile f(args->out);
    // The body is this command's; the task and fitted sections are other commands', kept as they were.
    std::string doc = render_results_markdown(r, cfg, {command, utc_now(), machine_description()});
    for (const auto& [begin, end] : {std::pair{kTaskSectionBegin, kTaskSectionEnd}, std::pair{kFittedSectionBegin, kFittedSectionEnd}})
      if (const std::string kept = extract_section(before, begin, end); !kept.empty()) doc = splice_section(doc, kept, begin, end);
    f.stream() << doc;
    f.commit();
    if (tty)
      std::fprintf(stderr, "hapticloc results: %zu runs in %.1f s -> %s\n", r.runs.size(), r.wall_s, args->out.c_str());
  });
}

}  // namespace hapticloc::cli
