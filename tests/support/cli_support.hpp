#pragma once
// Runs the built `hapticloc` binary as a process. Linked only into the CLI test binaries (tests/cli,
// tests/robustness_cli), the only ones that wait for the CLI build.
#include <string>

namespace hapticloc::testing {

struct CliResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

/// Runs the built `hapticloc` binary with `args` (a shell-quoted string), optional stdin file.
CliResult run_cli(const std::string& args, const std::string& stdin_file = "");

}  // namespace hapticloc::testing
