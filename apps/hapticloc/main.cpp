// hapticloc: localize features in flexible materials by touch (Platt, Permenter, Pfeiffer).
#include <cstdio>
#include <exception>
#include <iostream>

#include "commands.hpp"
#include "hapticloc/core/error.hpp"

int main(int argc, char** argv) {
  CLI::App app{"hapticloc: Bayesian localization of features in flexible materials from touch"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "hapticloc 0.1.0");
  hapticloc::cli::add_simulate(app);
  hapticloc::cli::add_train(app);
  hapticloc::cli::add_info(app);
  hapticloc::cli::add_localize(app);
  hapticloc::cli::add_evaluate(app);
  hapticloc::cli::add_query(app);
  hapticloc::cli::add_analyze(app);
  hapticloc::cli::add_results(app);
  hapticloc::cli::add_bench(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const hapticloc::InputError& e) {
    std::cerr << "hapticloc: error: " << e.what() << "\n";
    return 2;
  } catch (const hapticloc::ConfigError& e) {
    std::cerr << "hapticloc: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "hapticloc: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
