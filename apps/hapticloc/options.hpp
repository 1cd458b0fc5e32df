#pragma once
// Options shared by the subcommands that run a filter (localize, evaluate, ...), and terminal helpers.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>
#include <vector>

#include "hapticloc/filter/localizer.hpp"
#include "hapticloc/models/model_registry.hpp"

namespace hapticloc::cli {

struct FilterOptions {
  LocalizerOptions localizer;
  ModelConfig model;
};

/// Non-empty items of a comma-separated list ("a,b,,c" -> a, b, c).
std::vector<std::string> split_list(const std::string& s);

/// --seed, --particles, --process-var, --inject-fraction, --keep-belief, --k, --floor-fraction,
/// --sigma-x, --sigma-t, --proprio-channels, --tactile-channels. Defaults are the paper's.
void add_filter_options(CLI::App* sub, FilterOptions& o);

/// Progress on a terminal (stderr is a TTY), silence when piped.
class Progress {
 public:
  explicit Progress(std::string label);
  ~Progress();
  void update(std::size_t done, std::size_t total);
  /// The same with what is running now after the count (the line is cleared to its end).
  void update(std::size_t done, std::size_t total, const std::string& detail);
  bool enabled() const { return enabled_; }

 private:
  std::string label_;
  bool enabled_;
  int last_percent_ = -1;
  std::string last_detail_;
};

}  // namespace hapticloc::cli
