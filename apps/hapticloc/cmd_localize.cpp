// hapticloc localize (under construction)
#include "commands.hpp"

#include "hapticloc/core/error.hpp"

namespace hapticloc::cli {

void add_localize(CLI::App& app) {
  auto* sub = app.add_subcommand("localize", "(under construction)");
  sub->callback([] { throw ConfigError("'localize' is not built yet"); });
}

}  // namespace hapticloc::cli
