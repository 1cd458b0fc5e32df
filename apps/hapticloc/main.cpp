// hapticloc: localize features in flexible materials by touch (Platt, Permenter, Pfeiffer).
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <new>

#include "commands.hpp"
#include "hapticloc/core/error.hpp"
#include "hapticloc/io/atomic_file.hpp"
#include "options.hpp"

namespace {

int fail(int code, const std::string& message) {
  std::cerr << "hapticloc: error: " << message << "\n";
  return code;
}

// Everything printed to standard output must have arrived: a full disk or a closed pipe is an error.
int check_stdout() {
  std::cout.flush();
  if (!std::cout || std::fflush(stdout) != 0 || std::ferror(stdout))
    return fail(hapticloc::cli::kExitOutput, "cannot write to standard output");
  return hapticloc::cli::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace hapticloc::cli;
  hapticloc::remove_temporaries_on_signals();
  CLI::App app{"hapticloc: Bayesian localization of features in flexible materials from touch\n"
               "Exit status: 0 done, 1 internal error, 2 wrong option or input, 3 output not written, "
               "128+N killed by signal N (docs/errors.md)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "hapticloc 0.1.0");
  add_simulate(app);
  add_train(app);
  add_fit(app);
  add_info(app);
  add_localize(app);
  add_evaluate(app);
  add_query(app);
  add_analyze(app);
  add_results(app);
  add_bench(app);
  add_task(app);
  add_task_results(app);
  add_fit_results(app);
  add_report(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {  // --help, --version
    app.exit(e);
    return check_stdout();
  } catch (const CLI::ParseError& e) {
    // The option parser's own codes (105, 106, ...) are folded into the one convention.
    return fail(kExitUsage, std::string(e.what()) + " (see 'hapticloc " +
                                (app.get_subcommands().empty() ? std::string() : app.get_subcommands().front()->get_name() + " ") +
                                "--help')");
  } catch (const hapticloc::InputError& e) {
    return fail(kExitUsage, e.what());
  } catch (const hapticloc::ConfigError& e) {
    return fail(kExitUsage, e.what());
  } catch (const hapticloc::OutputError& e) {
    return fail(kExitOutput, e.what());
  } catch (const std::filesystem::filesystem_error& e) {
    return fail(kExitOutput, e.path1().string() + ": " + e.code().message());
  } catch (const std::bad_alloc&) {
    return fail(kExitInternal, "out of memory (a limit in docs/errors.md should have caught this: please report it)");
  } catch (const std::exception& e) {
    return fail(kExitInternal, std::string("internal error: ") + e.what());
  }
  return check_stdout();
}
