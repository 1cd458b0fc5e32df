#include "hapticloc/filter/resampling.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "hapticloc/core/error.hpp"

namespace hapticloc {

namespace {
constexpr double kNegInf = -std::numeric_limits<double>::infinity();
}

double normalize_log_weights(Eigen::Ref<Eigen::VectorXd> v) {
  const double uniform = -std::log(static_cast<double>(std::max<Eigen::Index>(1, v.size())));
  const double lse = log_sum_exp(v);
  if (!std::isfinite(lse)) {
    if (lse == std::numeric_limits<double>::infinity()) {
      // Some +inf entries: they share all the mass.
      Eigen::Index count = 0;
      for (Eigen::Index i = 0; i < v.size(); ++i) count += v[i] == lse;
      const double lw = -std::log(static_cast<double>(count));
      for (Eigen::Index i = 0; i < v.size(); ++i) v[i] = v[i] == lse ? lw : kNegInf;
      return lse;
    }
    v.setConstant(uniform);
    return kNegInf;
  }
  for (Eigen::Index i = 0; i < v.size(); ++i) v[i] = std::isnan(v[i]) ? kNegInf : v[i] - lse;
  return lse;
}

double effective_sample_size(const Eigen::Ref<const Eigen::VectorXd>& normalized_log_w) {
  const double s = (2.0 * normalized_log_w.array()).exp().sum();
  return s > 0.0 ? 1.0 / s : 0.0;
}

void systematic_resample(std::span<const double> w, double u, std::span<std::size_t> out) {
  const std::size_t n_in = w.size(), n = out.size();
  if (n == 0 || n_in == 0) return;
  const double step = 1.0 / static_cast<double>(n);
  std::size_t j = 0;
  double cum = w[0];
  for (std::size_t i = 0; i < n; ++i) {
    const double target = (u + static_cast<double>(i)) * step;
    while (target > cum && j + 1 < n_in) cum += w[++j];
    out[i] = j;
  }
}

void systematic_resample_rows(std::span<const double> w, double total, double u, const double* src, double* dst,
                              std::size_t count, std::span<std::uint32_t> pick) {
  const std::size_t n_in = w.size();
  if (count == 0 || n_in == 0) return;
  if (pick.size() < count)
    throw ConfigError("systematic_resample_rows: scratch holds " + std::to_string(pick.size()) + " entries for " +
                      std::to_string(count) + " pointers");
  const double step = total / static_cast<double>(count);
  // The merge of the pointers t_i = (u + i) * step with the running sum C_j (systematic_resample)
  // without its data-dependent branches: pointer i takes the first j with t_i <= C_j, so the
  // pointers up to j number F(C_j) = #{i : t_i <= C_j}; state j is stored at pick[F(C_(j-1))] (a
  // later j with the same start overwrites an earlier one that takes no pointer), and a running
  // maximum fills the repeats. F starts from a division and is corrected by the merge's own
  // comparison, so every pointer takes exactly the state the merge gives it (the corrections are
  // almost never taken).
  const auto last = static_cast<long>(count);
  const double inv_step = step > 0.0 ? 1.0 / step : 0.0;
  // g = c / step - u is within ~1e-11 of exact here (|g| <= count < 2^32): away from an integer by
  // more than kMargin, floor(g) + 1 is the count for certain; near one, the comparisons decide.
  constexpr double kMargin = 1e-6;
  const double span_end = static_cast<double>(count);
  auto pointers_up_to = [&](double c) -> long {
    const double g = c * inv_step - u;
    if (g < -kMargin) return 0;
    if (g >= span_end + kMargin) return last;
    const auto t = static_cast<long>(g);  // floor for g >= 0; g in [-kMargin, 0) goes to the comparisons
    const double f = g - static_cast<double>(t);
    long k = std::clamp(t + 1, 0L, last);
    if (f > kMargin && f < 1.0 - kMargin && g < span_end - kMargin) return k;
    while (k > 0 && (u + static_cast<double>(k - 1)) * step > c) --k;
    while (k < last && (u + static_cast<double>(k)) * step <= c) ++k;
    return k;
  };
  std::fill_n(pick.data(), count, 0u);
  double cum = 0.0;
  long start = 0;
  for (std::size_t j = 0; j + 1 < n_in && start < last; ++j) {
    cum += w[j];
    pick[static_cast<std::size_t>(start)] = static_cast<std::uint32_t>(j);
    start = pointers_up_to(cum);
  }
  // The last state takes every pointer beyond the others (the round-off of the sum), as in the merge.
  if (start < last) pick[static_cast<std::size_t>(start)] = static_cast<std::uint32_t>(n_in - 1);
  std::uint32_t run = 0;
  for (std::size_t i = 0; i < count; ++i) {
    run = std::max(run, pick[i]);
    dst[2 * i] = src[2 * static_cast<std::size_t>(run)];
    dst[2 * i + 1] = src[2 * static_cast<std::size_t>(run) + 1];
  }
}

void systematic_resample(const Eigen::Ref<const Eigen::VectorXd>& normalized_log_w, Rng& rng,
                         std::vector<std::size_t>& out) {
  const Eigen::VectorXd w = normalized_log_w.array().exp();
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  systematic_resample(std::span<const double>(w.data(), static_cast<std::size_t>(w.size())), u01(rng), out);
}

}  // namespace hapticloc
