#pragma once
// What every subcommand shares: strict option values, the filter and model options, checks done
// before anything is written, exit codes and terminal progress.
#include <CLI/CLI.hpp>
#include <cstdint>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "hapticloc/core/types.hpp"
#include "hapticloc/filter/localizer.hpp"
#include "hapticloc/map/haptic_map.hpp"
#include "hapticloc/models/model_registry.hpp"

namespace hapticloc::cli {

/// Exit status of `hapticloc` (docs/errors.md). A signal (Ctrl-C, SIGTERM) ends the run with the
/// shell's 128 + signal (130, 143) after removing the temporaries of unfinished outputs.
enum ExitCode : int {
  kExitOk = 0,
  kExitInternal = 1,  ///< a bug or an exhausted resource (out of memory): the message says which
  kExitUsage = 2,     ///< a wrong option, input file or input content: the message names it
  kExitOutput = 3,    ///< an output could not be written (disk full, no permission); nothing partial is left
};

// --- Strict option values: the whole text must be a decimal number in range (no hex, no "1e9" for
// an integer, no nan). Each throws CLI::ValidationError naming the option; the fuzzer calls them.
std::uint64_t parse_uint(const std::string& option, const std::string& text, std::uint64_t lo, std::uint64_t hi);
/// A finite real in [lo, hi] (lo excluded if `lo_open`).
double parse_real(const std::string& option, const std::string& text, double lo, double hi, bool lo_open = false);
/// A length with an optional unit suffix, returned in inches (the library's unit): "0.5mm", "0.02in",
/// "1.2 cm", "0.001m"; a bare number is inches. With `area`, the suffix is squared: "0.25mm2" (also
/// "mm^2"), a bare number in^2. Range [lo, hi] applies to the value in inches (or in^2).
double parse_length(const std::string& option, const std::string& text, double lo, double hi, bool lo_open,
                    bool area = false);
/// "X,Y" in inches (query --state).
Point2 parse_state(const std::string& option, const std::string& text);
/// "LOG:ROW", split at the last ':' so paths may contain colons.
std::pair<std::string, std::size_t> parse_row_ref(const std::string& option, const std::string& text);
/// A comma-separated list of integers in [lo, hi] (bench --particle-counts); at least one.
std::vector<std::size_t> parse_counts(const std::string& option, const std::string& text, std::size_t lo, std::size_t hi);

/// Run seeds (--seeds of bench, results, fit-results, report): comma-separated items, each a seed or
/// an inclusive range A-B of at most 100,001 seeds, every seed >= lo ("1-10,12" -> 1..10, 12); at
/// least one and at most 1,000,000 in all.
std::vector<std::uint64_t> parse_seed_list(const std::string& option, const std::string& text, std::uint64_t lo = 0);

/// The text of a document a command updates in place (docs/results.md); empty if it does not exist,
/// InputError if it cannot be read.
std::string read_document(const std::string& path);

/// Non-empty items of a comma-separated list ("a,b,,c" -> a, b, c).
std::vector<std::string> split_list(const std::string& s);

// --- Registration with the strict parsers as validators.
CLI::Option* add_count(CLI::App* sub, const std::string& name, std::size_t& value, std::size_t lo, std::size_t hi,
                       const std::string& help);
CLI::Option* add_count(CLI::App* sub, const std::string& name, int& value, int lo, int hi, const std::string& help);
CLI::Option* add_seed(CLI::App* sub, const std::string& name, std::uint64_t& value, const std::string& help);
CLI::Option* add_real(CLI::App* sub, const std::string& name, double& value, double lo, double hi, bool lo_open,
                      const std::string& help);

/// An option taking a length (or an area) with an optional unit (parse_length), stored in inches.
CLI::Option* add_length(CLI::App* sub, const std::string& name, double& inches, double lo, double hi, bool lo_open,
                        const std::string& help, bool area = false);

struct FilterOptions {
  LocalizerOptions localizer;
  ModelConfig model;
  CLI::Option* k_option = nullptr;  ///< to tell a given --k from the default (the map's k)
  /// Options that override a fitted value when given: (fitted parameter name, option).
  std::vector<std::pair<std::string, CLI::Option*>> fitted_options;
};

/// --k, --floor-fraction, --sigma-x, --sigma-t, --proprio-channels, --tactile-channels, --state-grid.
void add_model_options(CLI::App* sub, FilterOptions& o);
/// The model options plus --seed, --process-var, --inject-fraction, --filter-threads and, where the command runs one
/// filter of a chosen size over swipes, --particles and --keep-belief. Defaults are the paper's.
void add_filter_options(CLI::App* sub, FilterOptions& o, bool particles_and_belief = true);

/// Parameters the map stores are the defaults of every command that reads it: its k, and the values
/// `hapticloc fit` stored for `model` (none for an empty name or a map without fitted values).
/// Options given on the command line win. Returns the names of the fitted values applied.
std::vector<std::string> apply_map_defaults(FilterOptions& o, const HapticMap& map, const std::string& model = "");

/// Checks a model's size limits before it is built: at most limits::kMaxChannelsPerGroup channels per
/// group (ConfigError naming the group and the limit), k within the map. The lattice's nodes and
/// memory are bounded by the registry (choose_lattice). Returns a note to print, or empty.
std::string check_model_limits(const std::string& model, const HapticMap& map, ModelConfig& config);

/// Creates an output directory; OutputError naming it on failure (a file in the way, no permission).
void make_output_directory(const std::string& dir);
/// The same checks without creating anything, for before the work: OutputError if `dir` or its
/// nearest existing ancestor is not a directory.
void check_output_directory(const std::string& dir);

/// Prints "hapticloc CMD: warning: W" for each warning.
void print_warnings(const std::string& command, const std::vector<std::string>& warnings);

/// Progress on a terminal (stderr is a TTY), silence when piped. HAPTICLOC_PROGRESS=always|never
/// overrides the terminal test (CI logs, tests).
class Progress {
 public:
  explicit Progress(std::string label);
  ~Progress();
  void update(std::size_t done, std::size_t total);
  /// A phase without a count ("building the models").
  void status(const std::string& what);
  /// Ends the progress line, so the next message starts on its own line.
  void finish();
  /// The same with what is running now after the count (the line is cleared to its end).
  void update(std::size_t done, std::size_t total, const std::string& detail);
  bool enabled() const { return enabled_; }

 private:
  std::string label_;
  bool enabled_;
  bool dirty_ = false;
  int last_percent_ = -1;
  std::string last_detail_;
};

}  // namespace hapticloc::cli
