// hapticloc report: the paper's figures and an HTML report (docs/python.md, "Report"). The figures are drawn
// by the Python module's hapticloc.report (matplotlib), which this command runs with Debian's interpreter;
// every number in them comes from the library through the module.
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <filesystem>
#include <string>
#include <vector>

#include "commands.hpp"
#include "hapticloc/core/error.hpp"
#include "options.hpp"

#ifndef HAPTICLOC_PYTHON
#define HAPTICLOC_PYTHON "/usr/bin/python3"
#endif
#ifndef HAPTICLOC_SOURCE_DIR
#define HAPTICLOC_SOURCE_DIR ""
#endif
#ifndef HAPTICLOC_PYTHON_DIRS
#define HAPTICLOC_PYTHON_DIRS ""
#endif

namespace hapticloc::cli {

void add_report(CLI::App& app) {
  struct Args {
    std::string out, seeds, features = "bump,snap,grommet", models;
    bool quick = false;
  };
  auto args = std::make_shared<Args>();
  auto* sub = app.add_subcommand("report", "Simulate, evaluate and draw the paper's figures into DIR/index.html");
  sub->add_option("--out", args->out, "Directory for index.html and the figures (created)")->required();
  sub->add_option("--seeds", args->seeds, "Run seeds, e.g. 1,2,3 or 1-3 (default 1,2,3; with --quick 1,2)");
  sub->add_option("--features", args->features, "Comma-separated features")->capture_default_str();
  sub->add_option("--models", args->models, "Comma-separated models (default: the paper's four)");
  sub->add_flag("--quick", args->quick, "Small runs (2 training scans, 6 test swipes, 40 particles): for tests");
  sub->callback([args] {
    check_output_directory(args->out);
    std::string seeds;  // expanded (ranges included) for the Python module's comma-separated list
    if (!args->seeds.empty())
      for (const auto s : parse_seed_list("--seeds", args->seeds)) seeds += (seeds.empty() ? "" : ",") + std::to_string(s);
    // The module: where the build put it and where cmake --install puts it, before any PYTHONPATH given.
    std::string path = HAPTICLOC_PYTHON_DIRS;
    if (const char* p = std::getenv("PYTHONPATH"); p && *p) path += std::string(path.empty() ? "" : ":") + p;
    std::vector<std::string> argv{HAPTICLOC_PYTHON, "-m", "hapticloc.report", "--out", args->out, "--features", args->features};
    if (!seeds.empty()) argv.insert(argv.end(), {"--seeds", seeds});
    if (!args->models.empty()) argv.insert(argv.end(), {"--models", args->models});
    if (args->quick) argv.push_back("--quick");
    std::vector<char*> cargv;
    for (auto& a : argv) cargv.push_back(a.data());
    cargv.push_back(nullptr);
    std::cout.flush();
    const pid_t pid = ::fork();
    if (pid < 0) throw std::runtime_error("cannot start " + argv[0]);
    if (pid == 0) {
      ::setenv("PYTHONPATH", path.c_str(), 1);
      ::setenv("MPLBACKEND", "Agg", 1);
      // The tasks and the real-data example run through this CLI and the source tree's data (unless set).
      char self[4096];
      const ssize_t len = ::readlink("/proc/self/exe", self, sizeof self - 1);
      if (len > 0) {
        self[len] = '\0';
        ::setenv("HAPTICLOC_CLI", self, 0);
      }
      ::setenv("HAPTICLOC_SOURCE_DIR", HAPTICLOC_SOURCE_DIR, 0);
      ::execv(cargv[0], cargv.data());
      std::fprintf(stderr, "hapticloc: error: cannot run %s (install python3: bash scripts/setup.sh)\n", cargv[0]);
      ::_exit(127);
    }
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0) {
      if (errno != EINTR) throw std::runtime_error("waiting for the report's Python process failed");
    }
    if (WIFEXITED(status)) {
      switch (WEXITSTATUS(status)) {
        case 0: return;
        case 2: throw ConfigError("report: see the message above");
        case 3: throw OutputError(args->out, "the report could not be written (see above)");
        default:
          throw std::runtime_error("the report's Python process (" + argv[0] + " -m hapticloc.report) failed with status " +
                                   std::to_string(WEXITSTATUS(status)) +
                                   "; is the module built? (bash scripts/setup.sh builds it into build/python)");
      }
    }
    throw std::runtime_error("the report's Python process was killed by signal " + std::to_string(WTERMSIG(status)));
  });
}

}  // namespace hapticloc::cli
