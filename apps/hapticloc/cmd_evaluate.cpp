// hapticloc evaluate (under construction)
#include "commands.hpp"

#include "hapticloc/core/error.hpp"

namespace hapticloc::cli {

void add_evaluate(CLI::App& app) {
  auto* sub = app.add_subcommand("evaluate", "(under construction)");
  sub->callback([] { throw ConfigError("'evaluate' is not built yet"); });
}

}  // namespace hapticloc::cli
