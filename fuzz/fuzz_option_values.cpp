// Fuzzes the values of the command-line options: the strict parsers every subcommand uses and the
// option layer itself (CLI11 with the filter and model options). Any text gives a value in range or
// a CLI::ParseError naming the option, never a crash, a silent wrap-around or a non-finite value.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "options.hpp"

namespace {

const char* const kOptions[] = {"--seed",  "--particles",      "--process-var", "--inject-fraction", "--k",
                                "--floor-fraction", "--sigma-x", "--sigma-t",     "--proprio-channels",
                                "--tactile-channels", "--state-grid", "--filter-threads"};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace hapticloc::cli;
  if (size < 1) return 0;
  // data[0] picks the parser (mod 7) and, for the option layer (6), the option (div 7): the seeds in
  // fuzz/corpus/options carry that byte.
  const unsigned which = data[0];
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  try {
    switch (which % 7) {
      case 0: {
        const auto v = parse_uint("--n", text, 3, 1000);
        if (v < 3 || v > 1000) __builtin_trap();
        break;
      }
      case 1: {
        const double v = parse_real("--x", text, 0.0, 1.0, true);
        if (!(v > 0.0 && v <= 1.0)) __builtin_trap();
        break;
      }
      case 2: {
        const auto p = parse_state("--state", text);
        if (!std::isfinite(p.x) || !std::isfinite(p.y)) __builtin_trap();
        break;
      }
      case 3: (void)parse_row_ref("--measurement-row", text); break;
      case 4: {
        for (const auto n : parse_counts("--particle-counts", text, 1, 1000))
          if (n < 1 || n > 1000) __builtin_trap();
        break;
      }
      case 5: {
        const auto seeds = parse_seed_list("--seeds", text, 1);
        if (seeds.empty() || seeds.size() > 1000000) __builtin_trap();
        for (const auto s : seeds)
          if (s < 1) __builtin_trap();
        break;
      }
      default: {
        CLI::App app{"fuzz"};
        auto* sub = app.add_subcommand("run", "");
        FilterOptions o;
        add_filter_options(sub, o);
        const std::string option = kOptions[(which / 7) % (sizeof kOptions / sizeof *kOptions)];
        std::vector<std::string> args = {text, option, "run"};  // CLI11 parses a reversed vector
        app.parse(args);
        const auto& f = o.localizer.filter;
        if (f.particles < 1 || !std::isfinite(f.process_var) || !(f.inject_fraction >= 0 && f.inject_fraction <= 1) ||
            o.model.k < 1 || !std::isfinite(o.model.gmm_sigma_x) || !std::isfinite(o.model.gmm_sigma_t) ||
            !std::isfinite(o.model.floor_fraction) || !std::isfinite(o.model.state_grid) || f.threads < 1)
          __builtin_trap();
      }
    }
  } catch (const CLI::ParseError&) {
  }
  return 0;
}
