// hapticloc train: corpus CSV -> validated haptic map file.
#include <chrono>
#include <iostream>

#include "commands.hpp"
#include "hapticloc/io/corpus.hpp"
#include "hapticloc/map/map_file.hpp"

namespace hapticloc::cli {

void add_train(CLI::App& app) {
  struct Args {
    std::string corpus, out;
    std::size_t k = 30;
  };
  auto args = std::make_shared<Args>();
  auto* sub = app.add_subcommand("train", "Build a haptic map from a training corpus (Section III-A)");
  sub->add_option("--corpus", args->corpus, "Training corpus CSV (with x, y states); its sidecar FILE.json is read if present")->required();
  sub->add_option("--out", args->out, "Map file to write")->required();
  sub->add_option("--k", args->k, "Neighbourhood size the map is validated for (Eq. 4-7)")->capture_default_str()->check(CLI::PositiveNumber);
  sub->callback([args] {
    const auto t0 = std::chrono::steady_clock::now();
    CorpusReadOptions ro;
    ro.require_state = true;
    const Corpus corpus = read_corpus(args->corpus, ro);
    const auto map = HapticMap::build(corpus, MapConfig{args->k});
    save_map(*map, args->out);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cerr << "hapticloc train: " << map->size() << " training pairs, " << map->channels().size() << " channels -> "
              << args->out << " (" << s << " s)\n";
  });
}

}  // namespace hapticloc::cli
