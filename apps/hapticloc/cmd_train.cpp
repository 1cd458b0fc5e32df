// hapticloc train: corpus CSV -> validated haptic map file.
#include <chrono>
#include <iostream>

#include "commands.hpp"
#include "hapticloc/core/limits.hpp"
#include "hapticloc/io/corpus.hpp"
#include "hapticloc/io/paths.hpp"
#include "hapticloc/map/map_file.hpp"
#include "options.hpp"

namespace hapticloc::cli {

void add_train(CLI::App& app) {
  struct Args {
    std::string corpus, out;
    std::size_t k = 30;
  };
  auto args = std::make_shared<Args>();
  auto* sub = app.add_subcommand("train", "Build a haptic map from a training corpus (Section III-A)");
  sub->add_option("--corpus", args->corpus, "Training corpus CSV (with x, y states); its sidecar FILE.json is read if present")->required();
  sub->add_option("--out", args->out, "Map file to write (a temporary renamed into place)")->required();
  add_count(sub, "--k", args->k, 1, limits::kMaxK,
            "Neighbourhood size the map is validated for and stores as the default of the commands that read it "
            "(Eq. 4-7)");
  sub->callback([args] {
    const auto t0 = std::chrono::steady_clock::now();
    require_input_file(args->corpus);
    refuse_outputs_over_inputs({{"--out", args->out}},
                               {{"--corpus", args->corpus}, {"the corpus's sidecar", sidecar_path(args->corpus)}});
    CorpusReadOptions ro;
    ro.require_state = true;
    Progress progress("train: reading " + args->corpus);
    ro.progress = [&progress](std::uintmax_t done, std::uintmax_t total) {
      progress.update(static_cast<std::size_t>(done), static_cast<std::size_t>(total));
    };
    const Corpus corpus = read_corpus(args->corpus, ro);
    progress.finish();
    print_warnings("train", corpus.warnings);
    const auto map = HapticMap::build(corpus, MapConfig{args->k});
    save_map(*map, args->out);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cerr << "hapticloc train: " << map->size() << " training pairs, " << map->channels().size() << " channels ("
              << "lengths in " << corpus.sidecar.unit << ", " << corpus.unit_origin << ") -> " << args->out << " ("
              << s << " s)\n";
  });
}

}  // namespace hapticloc::cli
