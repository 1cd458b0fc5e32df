// hapticloc simulate: the embedded data source. Simulates the training scans and the test scan of
// Section III-A for one feature and writes them as corpora with JSON sidecars.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "commands.hpp"
#include "hapticloc/core/error.hpp"
#include "hapticloc/io/corpus.hpp"
#include "hapticloc/io/paths.hpp"
#include "hapticloc/sim/sim_config.hpp"
#include "hapticloc/sim/swipe_simulator.hpp"
#include "options.hpp"

namespace hapticloc::cli {

void add_simulate(CLI::App& app) {
  struct Args {
    std::string feature = "bump";
    std::uint64_t seed = 1;
    std::string out;
    std::string config;
    std::size_t train_scans = 0;
    double drift = 0;
  };
  auto args = std::make_shared<Args>();
  auto* sub = app.add_subcommand("simulate", "Simulate training and test scans over a feature (Section III-A)");
  auto* feature_opt = sub->add_option("--feature", args->feature, "bump, snap or grommet")->capture_default_str();
  add_seed(sub, "--seed", args->seed, "Run seed: every random draw of the run derives from it");
  sub->add_option("--out", args->out, "Directory for train.csv, test.csv and their .json sidecars (created)")->required();
  sub->add_option("--config", args->config,
                  "JSON file of simulator parameters (docs/simulator.md; same shape as the sidecar's extra.simulator)");
  add_count(sub, "--train-scans", args->train_scans, 1, 100000, "Override the number of training scans (default 6)");
  add_real(sub, "--drift", args->drift, 0.0, 100.0, false,
           "Test scan on a day B drifted by D (0: the training day; 1: a different day, docs/simulator.md)");
  sub->callback([args, feature_opt] {
    const auto t0 = std::chrono::steady_clock::now();
    sim::SimConfig config;
    check_output_directory(args->out);
    const std::string train = (std::filesystem::path(args->out) / "train.csv").string();
    const std::string test = (std::filesystem::path(args->out) / "test.csv").string();
    if (!args->config.empty()) {
      require_input_file(args->config);
      refuse_outputs_over_inputs({{"--out", train}, {"--out", sidecar_path(train)}, {"--out", test}, {"--out", sidecar_path(test)}},
                                 {{"--config", args->config}});
      config = sim::read_sim_config(args->config);
    }
    // --feature on the command line wins over the config file.
    if (feature_opt->count() > 0 || args->config.empty()) config.feature = args->feature;
    if (args->train_scans > 0) config.protocol.train_scans = static_cast<int>(args->train_scans);
    sim::validate(config);  // the limits too, before anything is simulated or written

    sim::SimulatedData data = sim::simulate(config, args->seed);
    if (args->drift > 0) {
      // Day B: the same material and robot, drifted sensors and squeeze, a slightly different feature.
      sim::SimConfig b = config;
      b.drift.level = args->drift;
      if (b.drift.seed == 0) b.drift.seed = sim::drift_seed(args->seed);
      data.test = sim::SwipeSimulator(b, args->seed).test_corpus();
    }
    make_output_directory(args->out);
    write_corpus(train, data.train);
    write_corpus(test, data.test);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cout << "hapticloc simulate: " << config.feature << " seed " << args->seed << ": " << data.train.size()
              << " training rows -> " << train << ", " << data.test.size() << " test rows -> " << test
              << " (+ .json sidecars, " << s << " s)\n";
  });
}

}  // namespace hapticloc::cli
