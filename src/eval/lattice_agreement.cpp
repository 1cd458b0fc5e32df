#include "hapticloc/eval/lattice_agreement.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "hapticloc/core/error.hpp"
#include "hapticloc/core/random.hpp"
#include "hapticloc/models/model_registry.hpp"

namespace hapticloc {

LatticeAgreement lattice_agreement(const MeasurementModel& fast, const MeasurementModel& exact, const HapticMap& map,
                                   const Corpus& log, const LatticeAgreementConfig& cfg) {
  if (!fast.lattice()) throw ConfigError("lattice agreement: model '" + fast.name() + "' has no lattice");
  if (exact.lattice()) throw ConfigError("lattice agreement: the reference '" + exact.name() + "' has a lattice");
  if (log.size() == 0) throw ConfigError("lattice agreement: the log has no rows");
  if (cfg.rows == 0 || cfg.states_per_row < 2) throw ConfigError("lattice agreement: needs rows >= 1 and states_per_row >= 2");
  if (!(cfg.window_nats > 0.0)) throw ConfigError("lattice agreement: window_nats must be > 0");
  LatticeAgreement a;
  a.model = fast.name();
  a.spacing = fast.lattice()->spacing;
  const Box2 box = map.bounds();
  const std::size_t rows = std::min(cfg.rows, log.size()), n = cfg.states_per_row;
  const bool truth = log.has_state();
  FastRng rng(cfg.seed);
  StateMatrix s(static_cast<Eigen::Index>(n), 2);
  Eigen::VectorXd lf(static_cast<Eigen::Index>(n)), le(static_cast<Eigen::Index>(n));
  const auto fws = fast.make_workspace(), ews = exact.make_workspace();
  std::vector<double> diff;
  for (std::size_t i = 0; i < rows; ++i) {
    const std::size_t row = i * log.size() / rows;
    for (std::size_t k = 0; k < n; ++k) {
      const auto r = static_cast<Eigen::Index>(k);
      if (truth && k < n / 2) {  // near the ground truth: where the filter's particles gather
        s(r, 0) = log.state(static_cast<Eigen::Index>(row), 0) + 0.1 * box.width() * (rng.uniform() - 0.5);
        s(r, 1) = log.state(static_cast<Eigen::Index>(row), 1) + 0.1 * box.height() * (rng.uniform() - 0.5);
      } else {
        s(r, 0) = box.x_min + box.width() * rng.uniform();
        s(r, 1) = box.y_min + box.height() * rng.uniform();
      }
    }
    const Measurement z = log.z.row(static_cast<Eigen::Index>(row)).transpose();
    fast.log_likelihood(s, z, lf, *fws);
    exact.log_likelihood(s, z, le, *ews);
    const double best = le.maxCoeff();
    if (!std::isfinite(best)) continue;  // nothing here could carry weight
    ++a.rows;
    a.states += n;
    for (std::size_t k = 0; k < n; ++k) {
      const auto r = static_cast<Eigen::Index>(k);
      if (!(le(r) > best - cfg.window_nats)) continue;
      ++a.weighted;
      if (!std::isfinite(lf(r))) {
        ++a.lattice_minus_inf;
        continue;
      }
      diff.push_back(std::abs(lf(r) - le(r)));
    }
  }
  if (!diff.empty()) {
    std::sort(diff.begin(), diff.end());
    a.median = diff[diff.size() / 2];
    a.p95 = diff[diff.size() * 95 / 100];
    a.max = diff.back();
  }
  return a;
}

std::optional<LatticeAgreement> lattice_agreement(const std::string& name, const std::shared_ptr<const HapticMap>& map,
                                                  const ModelConfig& config, const Corpus& log,
                                                  const LatticeAgreementConfig& agreement) {
  if (config.state_grid == 0.0) return std::nullopt;
  const MeasurementModelPtr fast = make_model(name, map, config);
  if (!fast->lattice()) return std::nullopt;
  ModelConfig exact = config;
  exact.state_grid = 0.0;
  return lattice_agreement(*fast, *make_model(name, map, exact), *map, log, agreement);
}

nlohmann::json to_json(const LatticeAgreement& a) {
  return {{"model", a.model},       {"spacing", a.spacing},   {"rows", a.rows},
          {"states", a.states},     {"weighted", a.weighted}, {"lattice_minus_inf", a.lattice_minus_inf},
          {"median", a.median},     {"p95", a.p95},           {"max", a.max}};
}

}  // namespace hapticloc
