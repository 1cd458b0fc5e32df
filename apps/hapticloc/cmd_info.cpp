// hapticloc info (under construction)
#include "commands.hpp"

#include "hapticloc/core/error.hpp"

namespace hapticloc::cli {

void add_info(CLI::App& app) {
  auto* sub = app.add_subcommand("info", "(under construction)");
  sub->callback([] { throw ConfigError("'info' is not built yet"); });
}

}  // namespace hapticloc::cli
