// hapticloc simulate: the embedded data source. Simulates the training scans and the test scan of
// Section III-A for one feature and writes them as corpora with JSON sidecars.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "commands.hpp"
#include "hapticloc/core/error.hpp"
#include "hapticloc/io/corpus.hpp"
#include "hapticloc/sim/swipe_simulator.hpp"

namespace hapticloc::cli {

void add_simulate(CLI::App& app) {
  struct Args {
    std::string feature = "bump";
    std::uint64_t seed = 1;
    std::string out;
    std::string config;
    int train_scans = 0;
  };
  auto args = std::make_shared<Args>();
  auto* sub = app.add_subcommand("simulate", "Simulate training and test scans over a feature (Section III-A)");
  auto* feature_opt = sub->add_option("--feature", args->feature, "bump, snap or grommet")->capture_default_str();
  sub->add_option("--seed", args->seed, "Run seed: every random draw of the run derives from it")->capture_default_str();
  sub->add_option("--out", args->out, "Directory for train.csv, test.csv and their .json sidecars (created)")->required();
  sub->add_option("--config", args->config,
                  "JSON file of simulator parameters (docs/simulator.md; same shape as the sidecar's extra.simulator)");
  sub->add_option("--train-scans", args->train_scans, "Override the number of training scans (default 6)")
      ->check(CLI::PositiveNumber);
  sub->callback([args, feature_opt] {
    const auto t0 = std::chrono::steady_clock::now();
    sim::SimConfig config;
    if (!args->config.empty()) {
      std::ifstream in(args->config);
      if (!in) throw InputError(args->config, 0, "", "cannot open simulator config");
      nlohmann::json j;
      try {
        j = nlohmann::json::parse(in);
      } catch (const nlohmann::json::exception& e) {  // syntax errors and numbers out of range alike
        throw InputError(args->config, 0, "", std::string("invalid JSON: ") + e.what());
      }
      try {
        config = sim::sim_config_from_json(j);
      } catch (const ConfigError& e) {
        throw InputError(args->config, 0, "", e.what());
      }
    }
    // --feature on the command line wins over the config file.
    if (feature_opt->count() > 0 || args->config.empty()) config.feature = args->feature;
    if (args->train_scans > 0) config.protocol.train_scans = args->train_scans;

    const sim::SimulatedData data = sim::simulate(config, args->seed);
    std::error_code ec;
    std::filesystem::create_directories(args->out, ec);
    if (ec) throw InputError(args->out, 0, "", "cannot create output directory: " + ec.message());
    const std::string train = (std::filesystem::path(args->out) / "train.csv").string();
    const std::string test = (std::filesystem::path(args->out) / "test.csv").string();
    write_corpus(train, data.train);
    write_corpus(test, data.test);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cout << "hapticloc simulate: " << config.feature << " seed " << args->seed << ": " << data.train.size()
              << " training rows -> " << train << ", " << data.test.size() << " test rows -> " << test
              << " (+ .json sidecars, " << s << " s)\n";
  });
}

}  // namespace hapticloc::cli
