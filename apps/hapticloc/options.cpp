#include "options.hpp"

#include <unistd.h>

#include <sstream>

namespace hapticloc::cli {

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

void add_filter_options(CLI::App* sub, FilterOptions& o) {
  auto& f = o.localizer.filter;
  sub->add_option("--seed", f.seed, "Random seed of the run (each swipe's filter is seeded from it)")->capture_default_str();
  sub->add_option("--particles", f.particles, "Particle count (paper: 75)")->capture_default_str()->check(CLI::PositiveNumber);
  sub->add_option("--process-var", f.process_var, "Q = diag(q), inches^2 (paper: 0.0004)")->capture_default_str()->check(CLI::NonNegativeNumber);
  sub->add_option("--inject-fraction", f.inject_fraction, "Fraction re-drawn uniformly each step (paper: 0.13)")
      ->capture_default_str()->check(CLI::Range(0.0, 1.0));
  sub->add_flag("--keep-belief", o.localizer.keep_belief_across_swipes, "Keep the belief across swipes (multi-swipe tasks)");
  sub->add_option("--k", o.model.k, "Neighbours of the local Gaussians, Eq. 4-7 (paper: 30)")->capture_default_str()->check(CLI::PositiveNumber);
  sub->add_option("--floor-fraction", o.model.floor_fraction, "Covariance floor as a fraction of each channel's corpus std")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  sub->add_option("--sigma-x", o.model.gmm_sigma_x, "Sigma_x = diag(s) of Eq. 9, inches^2 (paper: 0.0075)")->capture_default_str();
  sub->add_option("--sigma-t", o.model.gmm_sigma_t, "Sigma_t = diag(s) of Eq. 9, channel units^2 (paper: 0.001)")->capture_default_str();
  sub->add_option("--proprio-channels", o.model.proprio_channels, "Channel selector of the proprioceptive part")->capture_default_str();
  sub->add_option("--tactile-channels", o.model.tactile_channels, "Channel selector of the tactile part")->capture_default_str();
  sub->add_option("--state-grid", o.model.state_grid,
                  "Lattice spacing the models are evaluated on, inches: < 0 auto from the data, 0 exact")
      ->capture_default_str();
  sub->add_option("--filter-threads", f.threads, "Threads of the filter's per-particle loops (results do not depend on it)")
      ->capture_default_str()->check(CLI::Range(1, 256));
}

Progress::Progress(std::string label) : label_(std::move(label)), enabled_(::isatty(STDERR_FILENO) == 1) {}

Progress::~Progress() {
  if (enabled_ && last_percent_ >= 0) std::fprintf(stderr, "\n");
}

void Progress::update(std::size_t done, std::size_t total) {
  if (!enabled_ || total == 0) return;
  const int p = static_cast<int>(100 * done / total);
  if (p == last_percent_) return;
  last_percent_ = p;
  std::fprintf(stderr, "\r%s: %3d%% (%zu/%zu)", label_.c_str(), p, done, total);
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
