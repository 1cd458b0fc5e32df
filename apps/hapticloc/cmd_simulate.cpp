// hapticloc simulate (under construction)
#include "commands.hpp"

#include "hapticloc/core/error.hpp"

namespace hapticloc::cli {

void add_simulate(CLI::App& app) {
  auto* sub = app.add_subcommand("simulate", "(under construction)");
  sub->callback([] { throw ConfigError("'simulate' is not built yet"); });
}

}  // namespace hapticloc::cli
