#include "hapticloc/eval/sensor_bias.hpp"

#include <algorithm>
#include <string>

#include "hapticloc/core/error.hpp"

namespace hapticloc {

Compensation compensation_by_name(const std::string& name) {
  if (name == "none") return Compensation::kNone;
  if (name == "rezero") return Compensation::kRezero;
  if (name == "online") return Compensation::kOnline;
  throw ConfigError("unknown compensation '" + name + "' (valid: none, rezero, online)");
}

const char* compensation_name(Compensation c) {
  switch (c) {
    case Compensation::kNone: return "none";
    case Compensation::kRezero: return "rezero";
    case Compensation::kOnline: return "online";
  }
  return "?";
}

SensorBias::SensorBias(Eigen::VectorXd z_off, std::size_t window, double gate)
    : z_off_(std::move(z_off)), bias_(Eigen::VectorXd::Zero(z_off_.size())), window_(std::max<std::size_t>(1, window)),
      gate_(gate) {}

void SensorBias::rezero(const MeasurementMatrix& s) {
  if (s.rows() == 0 || s.cols() != z_off_.size()) throw ConfigError("re-zeroing needs a sample with the map's channels");
  bias_ = s.colwise().mean().transpose() - z_off_;
}

bool SensorBias::update(const Measurement& z, double p_off) {
  if (!(p_off >= gate_) || z.size() != z_off_.size() || !z.allFinite()) return false;
  ++n_;
  const double a = 1.0 / static_cast<double>(std::min(n_, window_));
  bias_ += a * ((z - z_off_) - bias_);
  return true;
}

}  // namespace hapticloc
