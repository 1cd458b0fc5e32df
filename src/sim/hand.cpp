#include "hapticloc/sim/hand.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace hapticloc::sim {
namespace {

// Column sensitivities of the load cell: the spring element is built to see torques about the cap
// centre about as well as forces (Fig. 3).
constexpr std::array<double, kLoads> kColumnScale{1.0, 1.0, 1.0, 3.0, 3.0, 3.0, 1.0, 1.0};

}  // namespace

const char* sensor_name(Finger f) { return f == Finger::Index ? "index_tip" : "middle_tip"; }

HandModel::HandModel(const HandConfig& config) : config_(config) {
  // Contact patch quadrature: centre, 6 points at 0.5 a, 12 at 0.88 a, weighted by ring area times
  // a Hertz-like pressure sqrt(1 - (r/a)^2).
  const double a = config_.tip_radius;
  const double pi = std::numbers::pi;
  auto pressure = [](double u) { return std::sqrt(std::max(1.0 - u * u, 0.0)); };
  patch_points_[0] = {0.0, 0.0};
  patch_weights_[0] = 0.25 * 0.25 * pressure(0.0);
  for (int i = 0; i < 6; ++i) {
    const double th = 2.0 * pi * i / 6.0;
    patch_points_[1 + i] = {0.5 * a * std::cos(th), 0.5 * a * std::sin(th)};
    patch_weights_[1 + i] = (0.7 * 0.7 - 0.25 * 0.25) / 6.0 * pressure(0.5);
  }
  for (int i = 0; i < 12; ++i) {
    const double th = 2.0 * pi * (i + 0.5) / 12.0;
    patch_points_[7 + i] = {0.88 * a * std::cos(th), 0.88 * a * std::sin(th)};
    patch_weights_[7 + i] = (1.0 - 0.7 * 0.7) / 12.0 * pressure(0.88);
  }
  double wsum = 0.0;
  for (double w : patch_weights_) wsum += w;
  for (double& w : patch_weights_) w /= wsum;

  // The gauge matrices belong to the robot, not the run: drawn from the calibration seed, redrawn
  // until well conditioned so that no two loads give the same signals (Section II-A).
  Rng cal(config_.calibration_seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int f = 0; f < kFingers; ++f) {
    Eigen::Matrix<double, kGauges, kLoads> g;
    for (;;) {
      for (int i = 0; i < kGauges; ++i)
        for (int j = 0; j < kLoads; ++j) g(i, j) = normal(cal) * kColumnScale[static_cast<std::size_t>(j)];
      Eigen::JacobiSVD<Eigen::MatrixXd> svd(g);
      const auto& s = svd.singularValues();
      if (s(kLoads - 1) > 0.1 * s(0)) break;
    }
    for (int i = 0; i < kGauges; ++i)
      for (int j = 0; j < kLoads; ++j) gauge_matrix_[f][static_cast<std::size_t>(i * kLoads + j)] = g(i, j);
    Eigen::Matrix<double, kGauges, 1> b;
    for (int i = 0; i < kGauges; ++i) b(i) = normal(cal);
    b *= config_.gauge_offset * config_.squeeze_force / b.norm();
    for (int i = 0; i < kGauges; ++i) gauge_offset_[f][static_cast<std::size_t>(i)] = b(i);
  }
  // Scale of the gauge noise: rms of the signals at rest on a flat, nominal surface.
  SurfacePoint flat;
  flat.friction = 0.35;
  for (int f = 0; f < kFingers; ++f) {
    const auto s = gauges(static_cast<Finger>(f), load(flat, 1.0, 0.0));
    double ss = 0.0;
    for (double v : s) ss += v * v;
    gauge_rms_[f] = std::sqrt(ss / kGauges);
  }
}

Point2 HandModel::offset(Finger f) const {
  return f == Finger::Index ? config_.index_offset : config_.middle_offset;
}

HandGeometry HandModel::geometry() const {
  HandGeometry g;
  g.sensor_offsets[sensor_name(Finger::Index)] = config_.index_offset;
  g.sensor_offsets[sensor_name(Finger::Middle)] = config_.middle_offset;
  return g;
}

SurfacePoint HandModel::contact(const Material& material, Point2 tip) const {
  SurfacePoint out = material.at(tip);  // friction and stiffness at the patch centre
  const Feature& feature = material.feature();
  out.height = 0.0;
  out.gradient = {0.0, 0.0};
  const Point2 d = tip - feature.center;
  const double reach = feature.outer_radius + 0.1 + config_.tip_radius;
  if (d.x * d.x + d.y * d.y > reach * reach) return out;  // flat under the whole patch
  for (std::size_t i = 0; i < patch_points_.size(); ++i) {
    double h = 0.0;
    Point2 g;
    feature.height_and_gradient(tip + patch_points_[i], h, g);
    out.height += patch_weights_[i] * h;
    out.gradient = out.gradient + patch_weights_[i] * g;
  }
  return out;
}

std::array<double, 3> HandModel::fingertip(Finger f, double height, double squeeze) const {
  const Point2 o = offset(f);
  const Point2 other = offset(f == Finger::Index ? Finger::Middle : Finger::Index);
  // Lateral direction of the proximal joint's arc: the index swings towards the middle finger, the
  // middle finger away from the index (Section III-C).
  const double towards_other = other.y >= o.y ? 1.0 : -1.0;
  const double lateral = f == Finger::Index ? towards_other * config_.index_lateral_gain * height
                                            : -towards_other * config_.middle_lateral_gain * height;
  const double gap = f == Finger::Index ? config_.index_gap : config_.middle_gap;
  // A harder squeeze compresses the material: the fingertip sits closer to the thumb.
  const double z = gap + height - config_.compliance * (squeeze - 1.0);
  return {o.x, o.y + lateral, z};
}

std::array<double, 3> HandModel::distances(const std::array<double, 2>& heights,
                                           const std::array<double, 2>& squeeze) const {
  const auto a = fingertip(Finger::Index, heights[0], squeeze[0]);
  const auto b = fingertip(Finger::Middle, heights[1], squeeze[1]);
  auto len = [](double x, double y, double z) { return std::sqrt(x * x + y * y + z * z); };
  // The thumb tip is the origin of the hand frame.
  return {len(a[0] - b[0], a[1] - b[1], a[2] - b[2]), len(a[0], a[1], a[2]), len(b[0], b[1], b[2])};
}

ContactLoad HandModel::load(const SurfacePoint& s, double squeeze, double speed) const {
  const double f0 = config_.squeeze_force;
  const double gx = s.gradient.x, gy = s.gradient.y;
  // Torque-controlled closing force, scaled by the local contact stiffness, plus the torque loop's
  // lag while the fingertip is pushed up a slope at speed * dh/dx.
  double n = f0 * squeeze * s.stiffness + config_.damping * speed * gx;
  n = std::max(n, 0.05 * f0);
  const double nrm = std::sqrt(1.0 + gx * gx + gy * gy);
  const double tnrm = std::sqrt(1.0 + gx * gx);
  // Normal reaction along the surface normal (-gx, -gy, 1)/|.|, Coulomb friction against +x travel
  // along the surface tangent (1, 0, gx)/|.|.
  const double fx = n * (-gx / nrm) - s.friction * n / tnrm;
  const double fy = n * (-gy / nrm);
  const double fz = n * (1.0 / nrm) - s.friction * n * gx / tnrm;
  // Contact lands off the cap centre where the surface is tilted, on its uphill side, by the cap's
  // principal radius times the tilt along each axis. The R2 cap is a shell over a roughly
  // cylindrical spring element (Fig. 3): tightly curved across the finger (cap_radius), gently along
  // it (cap_radius_along; the fingers lie side by side across the swipe, so along = x). On a
  // sphere the normal reaction passes through the centre of curvature and Tz = cx Fy - cy Fx has
  // no normal-force part; on this cap it gets (Rx - Ry) N gx gy: the twist of an edge met
  // diagonally, a fourth latent independent of N, N gx and N gy (Section III-D's fourth dimension).
  const double cx = config_.cap_radius_along * gx / nrm, cy = config_.cap_radius * gy / nrm;
  ContactLoad l;
  l.v = {fx,
         fy,
         fz,
         cy * fz,
         -cx * fz,
         cx * fy - cy * fx,
         config_.gauge_nonlinearity * fz * fz / f0,
         config_.gauge_nonlinearity * f0 * (gx * gx + gy * gy)};
  return l;
}

std::array<double, kGauges> HandModel::gauges(Finger f, const ContactLoad& l) const {
  const auto& g = gauge_matrix_[static_cast<int>(f)];
  std::array<double, kGauges> s = gauge_offset_[static_cast<int>(f)];
  for (int i = 0; i < kGauges; ++i)
    for (int j = 0; j < kLoads; ++j)
      s[static_cast<std::size_t>(i)] += g[static_cast<std::size_t>(i * kLoads + j)] * l.v[static_cast<std::size_t>(j)];
  return s;
}

void normalize_unit(std::array<double, kGauges>& v) {
  double ss = 0.0;
  for (double x : v) ss += x * x;
  if (!(ss > 0.0) || !std::isfinite(ss)) return;
  const double inv = 1.0 / std::sqrt(ss);
  for (double& x : v) x *= inv;
}

}  // namespace hapticloc::sim
