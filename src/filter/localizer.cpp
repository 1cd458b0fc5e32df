#include "hapticloc/filter/localizer.hpp"

#include <cmath>

namespace hapticloc {

std::uint64_t swipe_seed(std::uint64_t run_seed, long scan, long swipe) {
  std::uint64_t z = run_seed ^ (static_cast<std::uint64_t>(scan) * 0x9E3779B97F4A7C15ULL) ^
                    (static_cast<std::uint64_t>(swipe) * 0xD1B54A32D192ED03ULL);
  z += 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

Localizer::Localizer(MeasurementModelPtr model, Box2 prior, LocalizerOptions options)
    : filter_(std::move(model), prior, options.filter), options_(options) {}

Localizer::Output Localizer::process(const LogRow& row) {
  Output out;
  const bool new_swipe = !previous_ || previous_->swipe != row.swipe || previous_->scan != row.scan;
  Point2 u{0.0, 0.0};
  if (new_swipe && (!previous_ || !options_.keep_belief_across_swipes)) {
    filter_.reset(swipe_seed(options_.filter.seed, row.scan, row.swipe));
    out.reset = true;
  } else if (!new_swipe || options_.keep_belief_across_swipes) {
    // Eq. 3 action: the hand's displacement (within a swipe; across swipes when the belief is kept).
    u = row.hand - previous_->hand;
  }
  previous_ = row;
  bool finite = row.z.size() > 0;
  for (Eigen::Index i = 0; i < row.z.size(); ++i) finite = finite && std::isfinite(row.z[i]);
  if (!finite || !std::isfinite(u.x) || !std::isfinite(u.y)) {
    if (!std::isfinite(u.x) || !std::isfinite(u.y)) u = {0.0, 0.0};
    out.estimate = filter_.predict_only(u);
    out.skipped = true;
    ++skipped_;
    return out;
  }
  out.estimate = filter_.step(u, row.z);
  return out;
}

}  // namespace hapticloc
