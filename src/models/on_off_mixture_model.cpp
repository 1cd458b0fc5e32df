#include "hapticloc/models/on_off_mixture_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "hapticloc/core/error.hpp"
#include "hapticloc/models/gaussian.hpp"
#include "hapticloc/models/lazy_mixture_model.hpp"
#include "hapticloc/models/model_registry.hpp"
#include "model_common.hpp"

namespace hapticloc {

namespace {
constexpr double kNegInf = -std::numeric_limits<double>::infinity();

struct SensorScratch {
  Eigen::VectorXd zs, y;
  double log_off = 0.0;
  ExactKernelMixture::Scratch exact;
  LatticeKernelMixture::Scratch lattice;
  std::vector<std::uint32_t> on_nodes;
  std::vector<std::size_t> on_pos;
  std::vector<double> on_values;
};
struct Workspace final : ModelWorkspace {
  std::vector<SensorScratch> sensors;
};
}  // namespace

OnOffMixtureModel::OnOffMixtureModel(std::shared_ptr<const HapticMap> map, std::vector<ChannelGroup> groups,
                                     OnOffParams params, std::optional<StateLattice> lattice, std::string name)
    : map_(std::move(map)), name_(std::move(name)), lattice_(std::move(lattice)) {
  if (!map_) throw ConfigError("model '" + name_ + "': no map");
  if (groups.empty()) throw ConfigError("model '" + name_ + "': no tactile sensors selected");
  const std::string src = map_->source().empty() ? std::string("the map") : "map '" + map_->source() + "'";

  if (params.on_feature) {
    if (params.on_feature->empty())
      throw ConfigError("model '" + name_ + "': the on-feature region given in the model configuration is empty; "
                        "give at least one disc or box");
    region_ = *params.on_feature;
  } else if (!map_->meta().on_feature.empty()) {
    region_ = map_->meta().on_feature;
  } else {
    throw ConfigError("model '" + name_ + "' needs an on-feature region (Section IV-A), but " + src +
                      " has none: add 'on_feature' (discs and/or boxes) to the training corpus sidecar JSON and "
                      "retrain");
  }
  const HandGeometry* hand = params.hand ? &*params.hand : (map_->meta().hand ? &*map_->meta().hand : nullptr);
  if (!hand)
    throw ConfigError("model '" + name_ + "' needs the hand geometry (tactile sensor offsets from the thumb, Eq. 11), "
                      "but " + src + " has none: add 'hand' to the training corpus sidecar JSON and retrain");
  std::string missing;
  for (const auto& g : groups)
    if (!hand->has(g.sensor)) missing += (missing.empty() ? "'" : ", '") + g.sensor + "'";
  if (!missing.empty())
    throw ConfigError("model '" + name_ + "': the hand geometry has no offset for tactile sensor(s) " + missing +
                      "; add them to 'hand' in the training corpus sidecar");

  const StateMatrix& X = map_->states();
  const double log2pi = std::log(2.0 * std::numbers::pi);
  for (auto& g : groups) {
    detail::check_channels(*map_, g.channels, name_);
    Sensor s;
    s.offset = hand->sensor_offsets.at(g.sensor);
    std::vector<std::uint32_t> on_rows, off_rows;
    for (Eigen::Index i = 0; i < X.rows(); ++i) {
      const Point2 a = Point2{X(i, 0), X(i, 1)} + s.offset;  // the training pair's own sensor position
      (region_.contains(a) ? on_rows : off_rows).push_back(static_cast<std::uint32_t>(i));
    }
    s.on_count = on_rows.size();
    s.off_count = off_rows.size();
    if (on_rows.empty() || off_rows.empty())
      throw ConfigError("model '" + name_ + "': no training state puts sensor '" + g.sensor + "' " +
                        (on_rows.empty() ? "on" : "off") + " the feature (offset " + std::to_string(s.offset.x) +
                        ", " + std::to_string(s.offset.y) + "); check the on-feature region and the hand offsets");
    KernelMixtureParams p = params.mixture;
    p.sigma_t = resolve_sigma_t(*map_, g.channels, p.sigma_t);
    p.fallback_k = std::min(std::max<std::size_t>(p.fallback_k, 1), on_rows.size());
    // Eq. 12: one Gaussian over every off-feature training pair, floored like the local Gaussians.
    sample_moments(map_->measurements(), off_rows, g.channels, s.off_mean, s.off_cov);
    s.off_cov.diagonal() += variance_floor(map_->channel_std(), g.channels, params.floor_fraction);
    CholeskyGaussian gauss;
    if (!gauss.compute(s.off_cov))
      throw ConfigError("model '" + name_ + "': the off-feature covariance of sensor '" + g.sensor + "' is not finite");
    s.off_lower = gauss.factor().triangularView<Eigen::Lower>();
    s.off_log_c = -0.5 * (gauss.log_det() + static_cast<double>(g.channels.size()) * log2pi);
    ExactKernelMixture exact(map_, g.channels, std::move(on_rows), p);
    if (lattice_) {
      s.on_lattice.emplace(std::move(exact), *lattice_);
      // Each node's branch, once: the region's test per node and call was most of a dense step.
      s.on_node_bits.assign((lattice_->nodes() + 63) / 64, 0);
      for (long j = 0; j < lattice_->ny; ++j)
        for (long i = 0; i < lattice_->nx; ++i)
          if (region_.contains(lattice_->node(i, j) + s.offset)) {
            const std::size_t q = lattice_->index(i, j);
            s.on_node_bits[q >> 6] |= std::uint64_t{1} << (q & 63);
          }
    } else
      s.on.emplace(std::move(exact));
    channels_.insert(channels_.end(), g.channels.begin(), g.channels.end());
    s.group = std::move(g);
    sensors_.push_back(std::move(s));
  }
  std::sort(channels_.begin(), channels_.end());
}

OnOffMixtureModel::OnOffMixtureModel(std::shared_ptr<const HapticMap> map, std::vector<ChannelGroup> groups,
                                     const ModelConfig& c, std::string name)
    : OnOffMixtureModel(map, std::move(groups),
                        OnOffParams{{c.gmm_sigma_x, c.gmm_sigma_t, c.gmm_cutoff_sigmas, std::max<std::size_t>(c.k, 1)},
                                    c.floor_fraction, c.on_feature, c.hand},
                        map ? choose_lattice(*map, c, false, true, 8.0 * 9.0) : std::nullopt, std::move(name)) {}

std::unique_ptr<ModelWorkspace> OnOffMixtureModel::make_workspace() const {
  auto ws = std::make_unique<Workspace>();
  ws->sensors.resize(sensors_.size());
  for (std::size_t k = 0; k < sensors_.size(); ++k) {
    auto& ss = ws->sensors[k];
    const auto d = static_cast<Eigen::Index>(sensors_[k].group.channels.size());
    ss.zs.resize(d);
    ss.y.resize(d);
    if (sensors_[k].on_lattice)
      ss.lattice = sensors_[k].on_lattice->make_scratch();
    else
      ss.exact = sensors_[k].on->make_scratch();
  }
  return ws;
}

void OnOffMixtureModel::reserve(std::size_t n, ModelWorkspace& base) const {
  MeasurementModel::reserve(n, base);
  const std::size_t nodes = lattice_ ? std::min(lattice_->nodes(), 4 * n) : 0;
  for (auto& ss : static_cast<Workspace&>(base).sensors) {
    ss.on_nodes.reserve(nodes);
    ss.on_pos.reserve(nodes);
    ss.on_values.reserve(nodes);
  }
}

void OnOffMixtureModel::prepare(const Measurement& z, ModelWorkspace& base) const {
  auto& ws = static_cast<Workspace&>(base);
  detail::check_measurement(*map_, channels_, z, name_);
  for (std::size_t k = 0; k < sensors_.size(); ++k) {
    const Sensor& s = sensors_[k];
    auto& ss = ws.sensors[k];
    for (std::size_t j = 0; j < s.group.channels.size(); ++j)
      ss.zs(static_cast<Eigen::Index>(j)) = z(static_cast<Eigen::Index>(s.group.channels[j]));
    ss.y = ss.zs - s.off_mean;
    s.off_lower.triangularView<Eigen::Lower>().solveInPlace(ss.y);
    const double v = s.off_log_c - 0.5 * ss.y.squaredNorm();  // Eq. 12: the same for every off-feature state
    ss.log_off = std::isfinite(v) ? v : kNegInf;
    if (s.on_lattice) s.on_lattice->prepare(ss.zs.data(), ss.lattice);
  }
}

void OnOffMixtureModel::exact_log_likelihood(const double* xy, std::size_t n, double* out, ModelWorkspace& base) const {
  auto& ws = static_cast<Workspace&>(base);
  for (std::size_t r = 0; r < n; ++r) {
    const Point2 x{xy[2 * r], xy[2 * r + 1]};
    if (!std::isfinite(x.x) || !std::isfinite(x.y)) {
      out[r] = kNegInf;
      continue;
    }
    double acc = 0.0;
    for (std::size_t k = 0; k < sensors_.size(); ++k) {
      const Sensor& s = sensors_[k];
      auto& ss = ws.sensors[k];
      // Eq. 11 with the delta approximation: the sensor sits at A(x) = x + o_s.
      acc += region_.contains(x + s.offset)
                 ? s.mixture().log_density(x, ss.zs.data(), s.on_lattice ? ss.lattice.exact : ss.exact)
                 : ss.log_off;
    }
    out[r] = acc;
  }
}

void OnOffMixtureModel::node_log_likelihood(std::span<const std::uint32_t> nodes, double* out,
                                            ModelWorkspace& base) const {
  auto& ws = static_cast<Workspace&>(base);
  std::fill_n(out, nodes.size(), 0.0);
  for (std::size_t k = 0; k < sensors_.size(); ++k) {
    const Sensor& s = sensors_[k];
    auto& ss = ws.sensors[k];
    ss.on_nodes.clear();
    ss.on_pos.clear();
    for (std::size_t q = 0; q < nodes.size(); ++q) {
      if (s.on_node(nodes[q])) {
        ss.on_nodes.push_back(nodes[q]);
        ss.on_pos.push_back(q);
      } else {
        out[q] += ss.log_off;
      }
    }
    ss.on_values.resize(ss.on_nodes.size());
    s.on_lattice->at_nodes(ss.on_nodes, ss.on_values.data(), ss.lattice);
    for (std::size_t q = 0; q < ss.on_nodes.size(); ++q) out[ss.on_pos[q]] += ss.on_values[q];
  }
}

}  // namespace hapticloc
