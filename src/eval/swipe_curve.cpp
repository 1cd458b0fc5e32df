#include "hapticloc/eval/swipe_curve.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hapticloc {

double position_along_swipe(Point2 state, Point2 center, Point2 dir) {
  const Point2 d = state - center;
  return d.x * dir.x + d.y * dir.y;
}

SwipeCurve::SwipeCurve(double bin_width) : width_(bin_width > 0 ? bin_width : 0.05) {}

SwipeCurve::Acc& SwipeCurve::at(long bin) {
  auto it = std::lower_bound(acc_.begin(), acc_.end(), bin, [](const auto& a, long b) { return a.first < b; });
  if (it == acc_.end() || it->first != bin) it = acc_.insert(it, {bin, Acc{}});
  return it->second;
}

void SwipeCurve::add(long swipe_key, double position, double error, double variance, double prior_error) {
  if (!std::isfinite(position) || !std::isfinite(error) || !std::isfinite(variance)) return;
  const double bin = std::floor(position / width_ + 0.5);
  if (!(std::fabs(bin) < 1e15)) return;  // beyond any long: the caller bounds the bin count (evaluate())
  Acc& a = at(static_cast<long>(bin));
  ++a.count;
  a.err += error;
  a.var += variance;
  a.prior += prior_error;
  if (std::find(a.swipes.begin(), a.swipes.end(), swipe_key) == a.swipes.end()) a.swipes.push_back(swipe_key);
}

void SwipeCurve::merge(const SwipeCurve& other) {
  for (const auto& [bin, o] : other.acc_) {
    Acc& a = at(bin);
    a.count += o.count;
    a.err += o.err;
    a.var += o.var;
    a.prior += o.prior;
    for (long s : o.swipes)
      if (std::find(a.swipes.begin(), a.swipes.end(), s) == a.swipes.end()) a.swipes.push_back(s);
  }
}

std::vector<CurveBin> SwipeCurve::bins() const {
  std::vector<CurveBin> out;
  for (const auto& [bin, a] : acc_) {
    if (a.count == 0) continue;
    const double n = static_cast<double>(a.count);
    out.push_back({static_cast<double>(bin) * width_, a.count, a.swipes.size(), a.err / n, a.var / n, a.prior / n});
  }
  return out;
}

CurveSummary summarize(const std::vector<CurveBin>& bins, double radius, std::size_t min_swipes) {
  CurveSummary s;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  s.min_mean_error = s.min_at = s.window_mean_error = s.window_mean_variance = nan;
  s.pre_contact_mean_error = s.pre_contact_mean_variance = s.post_contact_mean_error = nan;
  s.final_mean_error = s.prior_mean_error = nan;
  // Means over a window weight each bin equally (the curve as plotted), not each step.
  double we = 0, wv = 0, pe = 0, pv = 0, po = 0, pr = 0;
  std::size_t nw = 0, np = 0, npo = 0, nsteps = 0;
  for (const auto& b : bins) {
    if (b.swipes < min_swipes) continue;
    if (!(s.min_mean_error <= b.mean_error)) s.min_mean_error = b.mean_error, s.min_at = b.position;
    s.final_mean_error = b.mean_error;
    pr += b.mean_prior_error * static_cast<double>(b.count);
    nsteps += b.count;
    if (std::abs(b.position) <= radius) we += b.mean_error, wv += b.mean_variance, ++nw;
    if (b.position < -radius) pe += b.mean_error, pv += b.mean_variance, ++np;
    if (b.position >= 0 && b.position <= radius) po += b.mean_error, ++npo;
  }
  if (nw) s.window_mean_error = we / nw, s.window_mean_variance = wv / nw;
  if (np) s.pre_contact_mean_error = pe / np, s.pre_contact_mean_variance = pv / np;
  if (npo) s.post_contact_mean_error = po / npo;
  if (nsteps) s.prior_mean_error = pr / static_cast<double>(nsteps);
  return s;
}

}  // namespace hapticloc
