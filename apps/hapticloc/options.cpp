#include "options.hpp"

#include <unistd.h>

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>

#include "hapticloc/core/error.hpp"
#include "hapticloc/core/limits.hpp"
#include "hapticloc/eval/parameter_fit.hpp"
#include "hapticloc/io/sidecar.hpp"
#include "hapticloc/models/channel_groups.hpp"

namespace hapticloc::cli {

namespace {

std::string shown(const std::string& text) {
  return text.size() <= 40 ? "'" + text + "'" : "'" + text.substr(0, 40) + "...'";
}

std::string number_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// Validators report through CLI11, which prefixes the option's name.
CLI::Validator validator(std::function<void(const std::string&)> check, const std::string& desc) {
  return CLI::Validator(
      [check](std::string& s) -> std::string {
        try {
          check(s);
        } catch (const CLI::ValidationError& e) {
          // parse_* name the option themselves; CLI11 adds it again: keep the reason only.
          const std::string w = e.what();
          const auto colon = w.find(": ");
          return colon == std::string::npos ? w : w.substr(colon + 2);
        }
        return {};
      },
      desc);
}

}  // namespace

std::uint64_t parse_uint(const std::string& option, const std::string& text, std::uint64_t lo, std::uint64_t hi) {
  std::uint64_t v = 0;
  const char* b = text.data();
  const char* e = b + text.size();
  const auto [p, ec] = std::from_chars(b, e, v, 10);
  const bool digits = !text.empty() && text.find_first_not_of("0123456789") == std::string::npos;
  if (!digits || ec == std::errc::invalid_argument || p != e)
    throw CLI::ValidationError(option, "expected a whole number in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                                           "], got " + shown(text));
  if (ec == std::errc::result_out_of_range || v < lo || v > hi)
    throw CLI::ValidationError(option, shown(text) + " is out of range: the limit is [" + std::to_string(lo) + ", " +
                                           std::to_string(hi) + "]");
  return v;
}

double parse_real(const std::string& option, const std::string& text, double lo, double hi, bool lo_open) {
  double v = 0;
  const char* b = text.data();
  const char* e = b + text.size();
  if (b != e && *b == '+') ++b;
  const auto [p, ec] = std::from_chars(b, e, v, std::chars_format::general);
  const std::string range = std::string(lo_open ? "(" : "[") + number_text(lo) + ", " + number_text(hi) + "]";
  if (text.empty() || ec == std::errc::invalid_argument || p != e || (b != text.data() && (*b == '-' || *b == '+')))
    throw CLI::ValidationError(option, "expected a number in " + range + ", got " + shown(text));
  if (ec == std::errc::result_out_of_range || !std::isfinite(v) || v < lo || v > hi || (lo_open && v == lo))
    throw CLI::ValidationError(option, shown(text) + " is out of range: expected a finite number in " + range);
  return v;
}

double parse_length(const std::string& option, const std::string& text, double lo, double hi, bool lo_open, bool area) {
  // Split the number from a trailing unit: the unit is the letters (and "2" / "^2" for an area) at the end.
  std::string t = text;
  while (!t.empty() && t.back() == ' ') t.pop_back();
  std::size_t end = t.size();
  std::string power;
  if (area) {
    if (end >= 2 && t.compare(end - 2, 2, "^2") == 0) power = "^2", end -= 2;
    else if (end >= 1 && t[end - 1] == '2' && end >= 2 && std::isalpha(static_cast<unsigned char>(t[end - 2]))) power = "2", end -= 1;
  }
  std::size_t unit_begin = end;
  while (unit_begin > 0 && std::isalpha(static_cast<unsigned char>(t[unit_begin - 1]))) --unit_begin;
  // "1e-3" ends in a digit, "inf"/"nan" are letters with no number before them: both go to parse_real.
  const std::string unit = t.substr(unit_begin, end - unit_begin);
  if (unit.empty()) {
    if (!power.empty()) throw CLI::ValidationError(option, "expected a unit before '" + power + "' in " + shown(text));
    return parse_real(option, t, lo, hi, lo_open);
  }
  std::string number = t.substr(0, unit_begin);
  while (!number.empty() && number.back() == ' ') number.pop_back();
  double scale = 0;
  try {
    scale = inches_per_unit(unit);
  } catch (const ConfigError&) {
    throw CLI::ValidationError(option, "unknown length unit '" + unit + "' in " + shown(text) +
                                           " (valid: in, inch, mm, cm, m" + (area ? ", each followed by 2 or ^2" : "") + ")");
  }
  if (area && power.empty())
    throw CLI::ValidationError(option, shown(text) + " is an area: write the unit squared, e.g. " + number + unit + "2");
  if (area) scale *= scale;
  const double v = parse_real(option, number, -1e300, 1e300) * scale;
  if (!std::isfinite(v) || v < lo || v > hi || (lo_open && v == lo))
    throw CLI::ValidationError(option, shown(text) + " is out of range: expected " + (lo_open ? "(" : "[") + number_text(lo) +
                                           ", " + number_text(hi) + "] " + (area ? "in^2" : "in") + ", got " + number_text(v));
  return v;
}

Point2 parse_state(const std::string& option, const std::string& text) {
  const auto comma = text.find(',');
  if (comma == std::string::npos)
    throw CLI::ValidationError(option, "expected X,Y in inches, e.g. 1.1,0.5, got " + shown(text));
  const double m = limits::kMaxCoordinate;
  return {parse_real(option + " X", text.substr(0, comma), -m, m), parse_real(option + " Y", text.substr(comma + 1), -m, m)};
}

std::pair<std::string, std::size_t> parse_row_ref(const std::string& option, const std::string& text) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == text.size())
    throw CLI::ValidationError(option, shown(text) + ": expected LOG:ROW (ROW 0-based, header not counted)");
  const auto row = parse_uint(option + " ROW", text.substr(colon + 1), 0, 1'000'000'000'000ULL);
  return {text.substr(0, colon), static_cast<std::size_t>(row)};
}

std::vector<std::size_t> parse_counts(const std::string& option, const std::string& text, std::size_t lo, std::size_t hi) {
  std::vector<std::size_t> out;
  for (const auto& item : split_list(text)) out.push_back(static_cast<std::size_t>(parse_uint(option, item, lo, hi)));
  if (out.empty()) throw CLI::ValidationError(option, "expected a comma-separated list of whole numbers, got " + shown(text));
  return out;
}

std::vector<std::uint64_t> parse_seed_list(const std::string& option, const std::string& text, std::uint64_t lo) {
  std::vector<std::uint64_t> out;
  constexpr std::uint64_t kTop = std::numeric_limits<std::uint64_t>::max(), kMaxRange = 100000;
  constexpr std::size_t kMaxSeeds = 1000000;  // bounds the list's memory (a million runs is beyond any use)
  for (const auto& item : split_list(text)) {
    const auto dash = item.find('-', 1);
    const std::uint64_t a = parse_uint(option, item.substr(0, dash), lo, kTop);
    const std::uint64_t b = dash == std::string::npos ? a : parse_uint(option, item.substr(dash + 1), lo, kTop);
    if (b < a || b - a > kMaxRange)
      throw CLI::ValidationError(option, shown(item) + " is not a seed or a range A-B of at most " +
                                             std::to_string(kMaxRange + 1) + " seeds");
    if (out.size() + (b - a) >= kMaxSeeds)
      throw CLI::ValidationError(option, "more than " + std::to_string(kMaxSeeds) + " seeds in " + shown(text));
    for (std::uint64_t i = 0; i <= b - a; ++i) out.push_back(a + i);  // not s <= b: b may be 2^64-1
  }
  if (out.empty()) throw CLI::ValidationError(option, "names no seed, got " + shown(text));
  return out;
}

std::string read_document(const std::string& path) {
  if (!std::filesystem::exists(path)) return {};
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "", "cannot read the document to update");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

CLI::Option* add_count(CLI::App* sub, const std::string& name, std::size_t& value, std::size_t lo, std::size_t hi,
                       const std::string& help) {
  return sub->add_option(name, value, help + " [" + std::to_string(lo) + ", " + std::to_string(hi) + "]")
      ->capture_default_str()
      ->type_name("INT")
      ->check(validator([=](const std::string& s) { parse_uint(name, s, lo, hi); }, ""));
}

CLI::Option* add_count(CLI::App* sub, const std::string& name, int& value, int lo, int hi, const std::string& help) {
  return sub->add_option(name, value, help + " [" + std::to_string(lo) + ", " + std::to_string(hi) + "]")
      ->capture_default_str()
      ->type_name("INT")
      ->check(validator([=](const std::string& s) { parse_uint(name, s, static_cast<std::uint64_t>(lo), static_cast<std::uint64_t>(hi)); }, ""));
}

CLI::Option* add_seed(CLI::App* sub, const std::string& name, std::uint64_t& value, const std::string& help) {
  return sub->add_option(name, value, help)
      ->capture_default_str()
      ->type_name("UINT64")
      ->check(validator([=](const std::string& s) { parse_uint(name, s, 0, UINT64_MAX); }, ""));
}

CLI::Option* add_real(CLI::App* sub, const std::string& name, double& value, double lo, double hi, bool lo_open,
                      const std::string& help) {
  return sub->add_option(name, value, help)
      ->capture_default_str()
      ->type_name("REAL")
      ->check(validator([=](const std::string& s) { parse_real(name, s, lo, hi, lo_open); }, ""));
}

CLI::Option* add_length(CLI::App* sub, const std::string& name, double& inches, double lo, double hi, bool lo_open,
                        const std::string& help, bool area) {
  return sub->add_option(name)
      ->description(help + (area ? " (an area: bare number in^2, or e.g. 0.25mm2)" : " (bare number: inches, or e.g. 0.5mm)"))
      ->default_str(number_text(inches))
      ->type_name(area ? "AREA" : "LENGTH")
      // The check first: it reports a bad value once, named by CLI11; then the value is stored.
      ->check(validator([=](const std::string& s) { parse_length(name, s, lo, hi, lo_open, area); }, ""))
      ->each([&inches, name, lo, hi, lo_open, area](const std::string& s) { inches = parse_length(name, s, lo, hi, lo_open, area); });
}

void add_model_options(CLI::App* sub, FilterOptions& o) {
  auto& m = o.model;
  o.k_option = add_count(sub, "--k", m.k, 1, limits::kMaxK,
                         "Neighbours of the local Gaussians, Eq. 4-7 (default: the k stored in the map)")
                   ->default_str("");  // not ModelConfig's 30: the map's k
  o.fitted_options.push_back({"floor_fraction", add_real(sub, "--floor-fraction", m.floor_fraction, 0.0, 1e3, false,
           "Covariance floor as a fraction of each channel's corpus std (default: the map's fitted value, else 0.05)")});
  o.fitted_options.push_back({"gmm_sigma_x", add_length(sub, "--sigma-x", m.gmm_sigma_x, 0.0, 1e6, true,
                                                         "Sigma_x = diag(s) of Eq. 9 (default: the map's fitted value, else the paper's 0.0075 in^2)", true)});
  o.fitted_options.push_back({"gmm_sigma_t", nullptr});
  o.fitted_options.back().second = sub->add_option("--sigma-t", m.gmm_sigma_t,
                  "Sigma_t = diag(s) of Eq. 9, channel units^2 (paper: 0.001), or 'auto' (1% of the mean channel "
                  "variance of the sensor)")
      ->capture_default_str()
      ->type_name("REAL|auto")
      ->transform(CLI::Validator(
          [](std::string& s) -> std::string {
            if (s == "auto") {
              s = "0";  // ModelConfig: <= 0 is auto
              return {};
            }
            try {
              parse_real("--sigma-t", s, 0.0, 1e12, true);
            } catch (const CLI::ValidationError& e) {
              const std::string w = e.what();
              return w.substr(w.find(": ") + 2) + " or 'auto'";
            }
            return {};
          },
          ""));
  o.fitted_options.push_back({"gmm_sigma_t_per_channel", nullptr});
  o.fitted_options.back().second =
      sub->add_option_function<std::string>(
             "--sigma-t-shape", [&m](const std::string& v) { m.gmm_sigma_t_per_channel = v == "per-channel"; },
             "Sigma_t of Eq. 9: 'shared' (the paper's: one value for every channel) or 'per-channel' (scaled by each "
             "channel's corpus variance) (default: the map's fitted shape, else shared)")
          ->check(CLI::IsMember({"shared", "per-channel"}));
  sub->add_option("--proprio-channels", m.proprio_channels, "Channel selector of the proprioceptive part")->capture_default_str();
  sub->add_option("--tactile-channels", m.tactile_channels, "Channel selector of the tactile part")->capture_default_str();
  sub->add_option("--state-grid", m.state_grid,
                  "Lattice spacing the models are evaluated on: 'auto' (from the data, coarsened within the "
                  "lattice's node and memory limits), 0 exact, or a spacing (bare number: inches, or e.g. 0.1mm)")
      ->default_str("auto")
      ->type_name("REAL|auto")
      ->transform(CLI::Validator(
          [](std::string& s) -> std::string {
            if (s == "auto") {
              s = "-1";  // ModelConfig: < 0 is auto
              return {};
            }
            try {
              char buf[40];
              std::snprintf(buf, sizeof buf, "%.17g", parse_length("--state-grid", s, 0.0, 1e6, false));
              s = buf;  // in inches, with a unit suffix accepted (parse_length)
            } catch (const CLI::ValidationError& e) {
              const std::string w = e.what();
              return w.substr(w.find(": ") + 2) + " or 'auto'";
            }
            return {};
          },
          ""));
}

void add_filter_options(CLI::App* sub, FilterOptions& o, bool particles_and_belief) {
  auto& f = o.localizer.filter;
  add_seed(sub, "--seed", f.seed, "Random seed of the run (each swipe's filter is seeded from it)");
  if (particles_and_belief) add_count(sub, "--particles", f.particles, 1, limits::kMaxParticles, "Particle count (paper: 75)");
  o.fitted_options.push_back({"process_var", add_length(sub, "--process-var", f.process_var, 0.0, 1e6, false,
                                                         "Q = diag(q) (default: the map's fitted value, else the paper's 0.0004 in^2)", true)});
  o.fitted_options.push_back({"inject_fraction", add_real(sub, "--inject-fraction", f.inject_fraction, 0.0, 1.0, false,
                                                          "Fraction re-drawn uniformly each step (default: the map's fitted value, else the paper's 0.13)")});
  add_count(sub, "--filter-threads", f.threads, 1, 256, "Threads of the filter's per-particle loops (results do not depend on it)");
  add_real(sub, "--negligible-nats", f.negligible_nats, 0.0, 1e300, false,
           "Particles whose likelihood is this far below the best one's may be weighted by an upper bound of it "
           "(its weight stays below e^-N of the best one's either way; 1e300: every likelihood exact)");
  if (particles_and_belief)
    sub->add_flag("--keep-belief", o.localizer.keep_belief_across_swipes, "Keep the belief across swipes (multi-swipe tasks)");
  add_model_options(sub, o);
}

std::vector<std::string> apply_map_defaults(FilterOptions& o, const HapticMap& map, const std::string& model) {
  if (o.k_option == nullptr || o.k_option->count() == 0) o.model.k = map.config().k;
  if (model.empty() || !map.config().fitted) return {};
  std::vector<std::string> given;
  if (o.k_option && o.k_option->count() > 0) given.push_back("k");
  for (const auto& [name, opt] : o.fitted_options)
    if (opt && opt->count() > 0) given.push_back(name);
  return apply_fitted(*map.config().fitted, model, o.model, o.localizer.filter, given);
}

std::string check_model_limits(const std::string& model, const HapticMap& map, ModelConfig& config) {
  if (config.k > map.size())
    throw ConfigError("--k " + std::to_string(config.k) + " is larger than the map (" + std::to_string(map.size()) +
                      " training pairs); the map was trained with k = " + std::to_string(map.config().k));
  const auto names = model_names();
  if (std::find(names.begin(), names.end(), model) == names.end()) return {};  // make_model names the valid ones
  struct Group {
    std::string name;
    std::size_t d;
  };
  std::vector<Group> groups;
  const bool proprio = model.rfind("proprio", 0) == 0;
  const bool tactile = model.find("tactile") != std::string::npos;
  if (proprio)
    groups.push_back({"the proprioceptive channels (" + config.proprio_channels + ")",
                      select_channels(map.channels(), config.proprio_channels, model).size()});
  if (tactile)
    for (const auto& g : tactile_groups(map.channels(), config.tactile_channels, model))
      groups.push_back({"tactile sensor '" + g.sensor + "'", g.channels.size()});
  for (const auto& g : groups)
    if (g.d > limits::kMaxChannelsPerGroup)
      throw ConfigError("model '" + model + "': " + g.name + " has " + std::to_string(g.d) +
                        " channels, more than the limit of " + std::to_string(limits::kMaxChannelsPerGroup) +
                        " per group (a local Gaussian needs d^2 memory and d^3 time); select fewer with "
                        "--proprio-channels / --tactile-channels");
  return {};  // the lattice's memory is bounded by the registry (choose_lattice coarsens it)
}

void make_output_directory(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw OutputError(dir, "cannot create the output directory: " + ec.message());
  if (!std::filesystem::is_directory(dir, ec)) throw OutputError(dir, "exists and is not a directory");
}

void check_output_directory(const std::string& dir) {
  std::error_code ec;
  std::filesystem::path p = std::filesystem::absolute(dir, ec);
  while (!p.empty() && !std::filesystem::exists(p, ec) && p.has_parent_path() && p.parent_path() != p) p = p.parent_path();
  if (std::filesystem::exists(p, ec) && !std::filesystem::is_directory(p, ec))
    throw OutputError(dir, "cannot create the output directory: " + p.string() + " is not a directory");
}

void print_warnings(const std::string& command, const std::vector<std::string>& warnings) {
  for (const auto& w : warnings) std::cerr << "hapticloc " << command << ": warning: " << w << "\n";
}

namespace {
bool progress_wanted() {
  const char* force = std::getenv("HAPTICLOC_PROGRESS");
  if (force && std::string(force) == "always") return true;
  if (force && std::string(force) == "never") return false;
  return ::isatty(STDERR_FILENO) == 1;
}
}  // namespace

Progress::Progress(std::string label) : label_(std::move(label)), enabled_(progress_wanted()) {}

Progress::~Progress() { finish(); }

void Progress::finish() {
  if (enabled_ && dirty_) std::fprintf(stderr, "\n");
  dirty_ = false;
}

void Progress::update(std::size_t done, std::size_t total) {
  if (!enabled_ || total == 0) return;
  const int p = static_cast<int>(100.0 * static_cast<double>(done) / static_cast<double>(total));
  if (p == last_percent_) return;
  last_percent_ = p;
  dirty_ = true;
  std::fprintf(stderr, "\r%s: %3d%% (%zu/%zu)\033[K", label_.c_str(), p, done, total);
  std::fflush(stderr);
}

void Progress::status(const std::string& what) {
  if (!enabled_) return;
  dirty_ = true;
  std::fprintf(stderr, "\r%s: %s\033[K", label_.c_str(), what.c_str());
  std::fflush(stderr);
}

void Progress::update(std::size_t done, std::size_t total, const std::string& detail) {
  if (!enabled_ || total == 0) return;
  const int p = static_cast<int>(100 * done / total);
  if (p == last_percent_ && detail == last_detail_) return;
  last_percent_ = p;
  last_detail_ = detail;
  std::fprintf(stderr, "\r%s: %3d%% (%zu/%zu) %s\033[K", label_.c_str(), p, done, total, detail.c_str());
  std::fflush(stderr);
}

}  // namespace hapticloc::cli
