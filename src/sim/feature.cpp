#include "hapticloc/sim/feature.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "hapticloc/core/error.hpp"

namespace hapticloc::sim {
namespace {

constexpr double kPi = std::numbers::pi;

// Smootherstep on [0, 1] and its derivative: C2 edges, so slopes (tactile) vary smoothly.
double smooth(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * u * (u * (6.0 * u - 15.0) + 10.0);
}
double smooth_d(double u) {
  if (u <= 0.0 || u >= 1.0) return 0.0;
  return 30.0 * u * u * (1.0 - u) * (1.0 - u);
}

// Falls from 1 (r <= r0) to 0 (r >= r1); value and d/dr.
void falloff(double r, double r0, double r1, double& f, double& df) {
  const double w = std::max(r1 - r0, 1e-9);
  const double u = (r - r0) / w;
  f = 1.0 - smooth(u);
  df = -smooth_d(u) / w;
}

}  // namespace

FeatureElement FeatureElement::plateau(double height, double r_top, double r_foot, Point2 offset) {
  return {Kind::Plateau, height, r_top, r_foot, offset, {}};
}
FeatureElement FeatureElement::ring(double height, double radius, double half_width, Point2 offset) {
  return {Kind::Ring, height, radius, half_width, offset, {}};
}
FeatureElement FeatureElement::dome(double height, double radius, Point2 offset) {
  return {Kind::Dome, height, radius, 0.0, offset, {}};
}
FeatureElement FeatureElement::ripples(double height, double r_max, double wavelength, Point2 offset) {
  return {Kind::Ripples, height, r_max, wavelength, offset, {}};
}
FeatureElement FeatureElement::tilt(Point2 slope, double r_flat, double r_foot, Point2 offset) {
  return {Kind::Tilt, 0.0, r_flat, r_foot, offset, slope};
}

void FeatureElement::accumulate(Point2 d0, double& h, Point2& grad) const {
  const Point2 d = d0 - offset;
  const double r = norm(d);
  const Point2 ur = r > 1e-12 ? (1.0 / r) * d : Point2{0.0, 0.0};
  double v = 0.0, dv = 0.0;  // radial profile and its derivative
  switch (kind) {
    case Kind::Plateau: {
      falloff(r, r0, r1, v, dv);
      v *= height;
      dv *= height;
      break;
    }
    case Kind::Ring: {
      const double u = (r - r0) / std::max(r1, 1e-9);
      if (std::abs(u) < 1.0) {
        const double c = std::cos(0.5 * kPi * u);
        v = height * c * c;
        dv = -height * std::sin(kPi * u) * 0.5 * kPi / r1;
      }
      break;
    }
    case Kind::Dome: {
      if (r < r0) {
        const double q = 1.0 - (r / r0) * (r / r0);
        v = height * q * q;
        dv = height * 2.0 * q * (-2.0 * r / (r0 * r0));
      }
      break;
    }
    case Kind::Ripples: {
      // Ridges tapered to zero over the last wavelength before r0.
      const double lam = std::max(r1, 1e-9);
      double taper = 0.0, dtaper = 0.0;
      falloff(r, r0 - lam, r0, taper, dtaper);
      const double wave = 0.5 - 0.5 * std::cos(2.0 * kPi * r / lam);
      const double dwave = kPi / lam * std::sin(2.0 * kPi * r / lam);
      v = height * wave * taper;
      dv = height * (dwave * taper + wave * dtaper);
      break;
    }
    case Kind::Tilt: {
      double f = 0.0, df = 0.0;
      falloff(r, r0, r1, f, df);
      const double lin = slope.x * d.x + slope.y * d.y;
      h += lin * f;
      grad = grad + f * slope + (lin * df) * ur;
      return;
    }
  }
  h += v;
  grad = grad + dv * ur;
}

void Feature::height_and_gradient(Point2 p, double& h, Point2& grad) const {
  h = 0.0;
  grad = {0.0, 0.0};
  const Point2 d = p - center;
  // Every element vanishes beyond the outer radius plus a margin: skip the work off the feature.
  if (d.x * d.x + d.y * d.y > (outer_radius + 0.1) * (outer_radius + 0.1)) return;
  for (const auto& e : elements) e.accumulate(d, h, grad);
}

double Feature::height(Point2 p) const {
  double h = 0.0;
  Point2 g;
  height_and_gradient(p, h, g);
  return h;
}

double Feature::on_weight(Point2 p) const {
  double f = 0.0, df = 0.0;
  falloff(norm(p - center), outer_radius, outer_radius + 0.05, f, df);
  return f;
}

Feature Feature::bump() {
  Feature f;
  f.name = "bump";
  f.center = {1.117, 1.132};
  f.outer_radius = 0.5;
  f.edge_radius = 0.46;
  f.edge_band = 0.14;
  f.friction_factor = 0.9;   // same plastic, slightly smoother moulded surface
  f.stiffness_factor = 1.15; // the moulded dome is stiffer than the sheet
  f.flex = 0.8;              // flexible plastic: a harder squeeze flattens it noticeably
  // Flat top (the recess seen from the finger side, ~0.85 in across) with a steep rim 0.42-0.5 in:
  // proprioception responds on top, tactile slope on the rim (Fig. 5c, 5d).
  f.elements = {FeatureElement::plateau(0.24, 0.42, 0.5), FeatureElement::dome(0.035, 0.36, {0.02, 0.06})};
  return f;
}

Feature Feature::snap() {
  Feature f;
  f.name = "snap";
  f.center = {1.128, 1.109};
  f.outer_radius = 0.43;
  f.edge_radius = 0.40;
  f.edge_band = 0.12;
  f.friction_factor = 0.7;   // metal cap on fabric
  f.stiffness_factor = 1.3;
  f.flex = 0.25;
  // Socket rim + tilted cap with concentric ridges + central stud: height and slope vary over the
  // whole extent, so the snap stays informative while the fingers are on it (Section III-C, Fig. 7).
  f.elements = {FeatureElement::plateau(0.11, 0.36, 0.43),
                FeatureElement::tilt({0.06, -0.04}, 0.30, 0.40),
                FeatureElement::ripples(0.025, 0.34, 0.11),
                FeatureElement::dome(0.07, 0.15, {0.01, -0.008})};
  return f;
}

Feature Feature::grommet() {
  Feature f;
  f.name = "grommet";
  f.center = {1.109, 1.141};
  f.outer_radius = 0.35;
  f.edge_radius = 0.30;
  f.edge_band = 0.12;
  f.friction_factor = 0.7;   // metal ring
  f.stiffness_factor = 1.3;
  f.flex = 0.2;
  // A narrow raised ring (0.1 in wide at r = 0.3 in) around a hole where the squeezed fabric dips
  // slightly: the fingers leave it quickly (Section III-C).
  f.elements = {FeatureElement::ring(0.13, 0.30, 0.05), FeatureElement::plateau(-0.02, 0.18, 0.25)};
  return f;
}

std::vector<std::string> feature_names() { return {"bump", "snap", "grommet"}; }

Feature feature_by_name(const std::string& name) {
  if (name == "bump") return Feature::bump();
  if (name == "snap") return Feature::snap();
  if (name == "grommet") return Feature::grommet();
  std::string valid;
  for (const auto& n : feature_names()) valid += (valid.empty() ? "" : ", ") + n;
  throw ConfigError("unknown feature '" + name + "' (valid: " + valid + ")");
}

}  // namespace hapticloc::sim
