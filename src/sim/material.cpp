#include "hapticloc/sim/material.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace hapticloc::sim {

Material::Material(Feature feature, const MaterialConfig& config, Rng& rng)
    : feature_(std::move(feature)), config_(config) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int n = std::max(config_.variation_waves, 0);
  // Amplitude chosen so the field's rms is 1: each wave contributes a^2/2.
  const double amp = n > 0 ? std::sqrt(2.0 / n) : 0.0;
  auto draw = [&](std::vector<Wave>& waves) {
    for (int i = 0; i < n; ++i) {
      // Log-uniform wavelength, uniform direction and phase: smooth, non-periodic over the patch.
      const double lmin = config_.wavelength_min, lmax = config_.wavelength_max;
      const double lam = lmin * std::pow(lmax / lmin, unit(rng));
      const double dir = 2.0 * std::numbers::pi * unit(rng);
      const double k = 2.0 * std::numbers::pi / lam;
      waves.push_back({k * std::cos(dir), k * std::sin(dir), 2.0 * std::numbers::pi * unit(rng), amp});
    }
  };
  draw(friction_waves_);
  draw(stiffness_waves_);
}

double Material::sum_waves(const std::vector<Wave>& waves, Point2 p) {
  double s = 0.0;
  for (const auto& w : waves) s += w.amplitude * std::sin(w.kx * p.x + w.ky * p.y + w.phase);
  return s;
}

double Material::friction_field(Point2 p) const { return sum_waves(friction_waves_, p); }
double Material::stiffness_field(Point2 p) const { return sum_waves(stiffness_waves_, p); }

SurfacePoint Material::at(Point2 p) const {
  SurfacePoint s;
  feature_.height_and_gradient(p, s.height, s.gradient);
  const double on = feature_.on_weight(p);
  s.friction = config_.friction * (1.0 + config_.friction_variation * friction_field(p)) *
               (1.0 + on * (feature_.friction_factor - 1.0));
  s.stiffness = (1.0 + config_.stiffness_variation * stiffness_field(p)) *
                (1.0 + on * (feature_.stiffness_factor - 1.0));
  // Keep the physics sane for any parameter choice.
  s.friction = std::max(s.friction, 0.0);
  s.stiffness = std::max(s.stiffness, 0.05);
  return s;
}

}  // namespace hapticloc::sim
