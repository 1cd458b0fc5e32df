#pragma once
// In-memory synthetic corpora for the model tests (fixed seeds): a bump of radius 0.5 in at (1, 1)
// on a 2 x 2 in patch scanned by swipes along x, three proprioceptive channels and two tactile
// sensors with 8 unit-normalized channels each (edge response, like the paper's Fig. 5(d)/8).
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "hapticloc/io/corpus.hpp"
#include "hapticloc/map/haptic_map.hpp"

namespace hapticloc::testing {

inline const Point2 kBumpCenter{1.0, 1.0};
inline constexpr double kBumpRadius = 0.5;
inline const Point2 kIndexOffset{0.3, 0.25};
inline const Point2 kMiddleOffset{0.3, -0.25};

inline double bump_height(Point2 p) {
  const double r = norm(p - kBumpCenter) / kBumpRadius;
  return r < 1.0 ? 1.0 - r * r : 0.0;
}

/// Noise-free tactile 8-vector (before normalization) of a sensor at p.
inline Eigen::VectorXd tactile_raw(Point2 p) {
  const Point2 d = p - kBumpCenter;
  const double rho = norm(d), theta = std::atan2(d.y, d.x);
  const double edge = std::exp(-(rho - kBumpRadius) * (rho - kBumpRadius) / (2.0 * 0.1 * 0.1));
  Eigen::VectorXd v(8);
  for (int k = 0; k < 8; ++k) v(k) = 1.0 + 2.0 * edge * (1.0 + std::cos(theta - 2.0 * std::numbers::pi * k / 8.0));
  return v;
}

inline std::vector<std::string> synthetic_channels(bool prop = true, bool tact = true) {
  std::vector<std::string> names;
  if (prop) names = {"prop.thumb_index", "prop.thumb_middle", "prop.index_middle"};
  if (tact)
    for (const char* s : {"index_tip", "middle_tip"})
      for (int k = 0; k < 8; ++k) names.push_back(std::string("tact.") + s + "." + std::to_string(k));
  return names;
}

/// Measurement at state x in the synthetic layout; noise drawn from `rng`.
inline Eigen::VectorXd synthetic_measurement(Point2 x, Rng& rng, bool prop = true, bool tact = true) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<double> z;
  const double hi = bump_height(x + kIndexOffset), hm = bump_height(x + kMiddleOffset);
  if (prop) {
    z.push_back(0.1 + 0.5 * hi + 0.005 * n(rng));
    z.push_back(0.1 + 0.5 * hm + 0.005 * n(rng));
    z.push_back(0.2 + 0.3 * (hm - hi) + 0.005 * n(rng));
  }
  if (tact)
    for (Point2 o : {kIndexOffset, kMiddleOffset}) {
      Eigen::VectorXd v = tactile_raw(x + o);
      for (int k = 0; k < 8; ++k) v(k) += 0.01 * n(rng);
      v.normalize();  // the paper's tactile vectors are normalized: they lie on the unit sphere
      z.insert(z.end(), v.data(), v.data() + 8);
    }
  return Eigen::Map<Eigen::VectorXd>(z.data(), static_cast<Eigen::Index>(z.size()));
}

/// Swipes along x every `dy` in over [0, 2]^2, `scans` times with jittered y, points every `dx` in.
/// The sidecar carries the on-feature disc (radius 0.75 in) and the hand offsets.
inline Corpus synthetic_corpus(std::uint64_t seed, int scans = 2, double dx = 0.03, double dy = 0.1,
                               bool prop = true, bool tact = true) {
  Rng rng(seed);
  std::uniform_real_distribution<double> jit(-0.03, 0.03);
  Corpus c;
  c.source = "synthetic.csv";
  c.channels = ChannelLayout(synthetic_channels(prop, tact));
  std::vector<Point2> xs;
  std::vector<long> scan, swipe;
  for (int s = 0; s < scans; ++s)
    for (int w = 0; w * dy <= 2.0 + 1e-9; ++w) {
      const double y = w * dy + jit(rng);
      for (int i = 0; i * dx <= 2.0 + 1e-9; ++i) {
        xs.push_back({i * dx + 0.3 * jit(rng), y + 0.2 * jit(rng)});
        scan.push_back(s);
        swipe.push_back(w);
      }
    }
  const auto n = static_cast<Eigen::Index>(xs.size());
  c.state.resize(n, 2);
  c.hand.resize(n, 2);
  c.z.resize(n, static_cast<Eigen::Index>(c.channels.size()));
  for (Eigen::Index i = 0; i < n; ++i) {
    const Point2 x = xs[static_cast<std::size_t>(i)];
    c.state(i, 0) = c.hand(i, 0) = x.x;
    c.state(i, 1) = c.hand(i, 1) = x.y;
    c.z.row(i) = synthetic_measurement(x, rng, prop, tact).transpose();
    c.t.push_back(0.01 * static_cast<double>(i));
    c.line.push_back(static_cast<std::size_t>(i) + 2);
  }
  c.scan = scan;
  c.swipe = swipe;
  c.sidecar.feature = "bump";
  c.sidecar.feature_center = kBumpCenter;
  c.sidecar.feature_radius = kBumpRadius;
  c.sidecar.on_feature.discs.push_back({kBumpCenter, kBumpRadius + 0.25});
  HandGeometry hand;
  hand.sensor_offsets = {{"index_tip", kIndexOffset}, {"middle_tip", kMiddleOffset}};
  c.sidecar.hand = hand;
  return c;
}

/// A corpus of `n` random states in [0, 1]^2 with `d` random channels "prop.c<j>" in [0, 1).
inline Corpus random_corpus(std::uint64_t seed, int n, int d) {
  Rng rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Corpus c;
  c.source = "random.csv";
  std::vector<std::string> names;
  for (int j = 0; j < d; ++j) names.push_back("prop.c" + std::to_string(j));
  c.channels = ChannelLayout(names);
  c.state.resize(n, 2);
  c.hand.resize(n, 2);
  c.z.resize(n, d);
  for (int i = 0; i < n; ++i) {
    c.state(i, 0) = c.hand(i, 0) = u(rng);
    c.state(i, 1) = c.hand(i, 1) = u(rng);
    for (int j = 0; j < d; ++j) c.z(i, j) = u(rng);
    c.t.push_back(i);
    c.scan.push_back(0);
    c.swipe.push_back(0);
    c.line.push_back(static_cast<std::size_t>(i) + 2);
  }
  return c;
}

/// The state used as "true" in conformance tests: the middle sensor on the bump's slope near its
/// edge (tactile edge response and proprioceptive displacement both strong); the index sensor off.
inline Point2 true_state() {
  const double a = std::numbers::pi / 4.0;
  return Point2{kBumpCenter.x + 0.4 * std::cos(a), kBumpCenter.y + 0.4 * std::sin(a)} - kMiddleOffset;
}
/// A state inside the map where no sensor touches the feature.
inline Point2 flat_state() { return {0.05, 0.3}; }

}  // namespace hapticloc::testing
