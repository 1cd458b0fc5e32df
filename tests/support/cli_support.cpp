#include "support/cli_support.hpp"

#include <sys/wait.h>

#include <cstdlib>

#include "support/test_support.hpp"

namespace hapticloc::testing {

CliResult run_cli(const std::string& args, const std::string& stdin_file) {
  TempDir tmp;
  const std::string out = tmp.file("stdout"), err = tmp.file("stderr");
  std::string cmd = std::string("'") + HAPTICLOC_CLI + "' " + args + " >'" + out + "' 2>'" + err + "'";
  cmd += stdin_file.empty() ? " </dev/null" : " <'" + stdin_file + "'";
  const int status = std::system(cmd.c_str());
  CliResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128;
  r.out = read_text(out);
  r.err = read_text(err);
  return r;
}

}  // namespace hapticloc::testing
