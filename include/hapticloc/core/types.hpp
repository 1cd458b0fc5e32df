#pragma once
// Basic value types shared by every layer. Lengths are in inches (the internal unit: data in other
// units is converted when it is read, see io/sidecar.hpp). Public types hold no fixed-size
// vectorizable Eigen members, so they are safe in std::vector and across libraries.
#include <Eigen/Core>
#include <cstdint>
#include <random>

namespace hapticloc {

/// The one random engine type. It is always passed in; there is no global generator.
using Rng = std::mt19937_64;

/// N states (thumb-tip positions in the material frame, inches), one per row: column 0 is x, 1 is y.
using StateMatrix = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;

/// N measurements, one per row, channels in the order of a ChannelLayout.
using MeasurementMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// One measurement vector z, channels in the order of a ChannelLayout.
using Measurement = Eigen::VectorXd;

/// A point or displacement in the material plane (inches).
struct Point2 {
  double x = 0.0;
  double y = 0.0;
  friend Point2 operator+(Point2 a, Point2 b) { return {a.x + b.x, a.y + b.y}; }
  friend Point2 operator-(Point2 a, Point2 b) { return {a.x - b.x, a.y - b.y}; }
  friend Point2 operator*(double s, Point2 a) { return {s * a.x, s * a.y}; }
  friend bool operator==(Point2 a, Point2 b) = default;
};

double norm(Point2 p);

/// Axis-aligned box in the material plane (inches), used as the prior region.
struct Box2 {
  double x_min = 0.0, y_min = 0.0, x_max = 0.0, y_max = 0.0;
  bool contains(Point2 p) const { return p.x >= x_min && p.x <= x_max && p.y >= y_min && p.y <= y_max; }
  double width() const { return x_max - x_min; }
  double height() const { return y_max - y_min; }
  Point2 center() const { return {0.5 * (x_min + x_max), 0.5 * (y_min + y_max)}; }
};

/// Bounding box of the rows of `states` (empty input gives an all-zero box).
Box2 bounding_box(const StateMatrix& states);

}  // namespace hapticloc
