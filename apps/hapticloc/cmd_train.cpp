// hapticloc train (under construction)
#include "commands.hpp"

#include "hapticloc/core/error.hpp"

namespace hapticloc::cli {

void add_train(CLI::App& app) {
  auto* sub = app.add_subcommand("train", "(under construction)");
  sub->callback([] { throw ConfigError("'train' is not built yet"); });
}

}  // namespace hapticloc::cli
