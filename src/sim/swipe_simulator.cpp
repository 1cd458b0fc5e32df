#include "hapticloc/sim/swipe_simulator.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "hapticloc/core/error.hpp"

namespace hapticloc::sim {
namespace {

constexpr int kProp = 3;
constexpr int kChannels = kProp + kFingers * kGauges;

// Stream ids for derive_seed: every random quantity of a run comes from one of these.
constexpr std::uint64_t kStreamMaterial = 0, kStreamTrain = 1, kStreamTest = 2, kStreamDrift = 3;

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

ChannelLayout make_channels() {
  std::vector<std::string> names = {"prop.d_index_middle", "prop.d_index_thumb", "prop.d_middle_thumb"};
  for (Finger f : {Finger::Index, Finger::Middle})
    for (int k = 0; k < kGauges; ++k) names.push_back(std::string("tact.") + sensor_name(f) + "." + std::to_string(k));
  return ChannelLayout(std::move(names));
}

Material make_material(const SimConfig& config, std::uint64_t seed, const DayDrift& drift) {
  validate(config);
  Rng rng(derive_seed(seed, kStreamMaterial));
  Feature f = feature_by_name(config.feature);
  // Day B: the same feature slightly larger or smaller and stiffer or softer (scaled about its centre).
  const double k = drift.feature_size;
  for (auto& e : f.elements) {
    e.r0 *= k;
    e.r1 *= k;  // radii, widths and the ripples' wavelength alike: stretched laterally, heights kept
    e.offset = k * e.offset;
  }
  f.outer_radius *= k;
  f.edge_radius *= k;
  f.edge_band *= k;
  f.stiffness_factor *= drift.feature_stiffness;
  return Material(std::move(f), config.material, rng);
}

// Grows `c` to hold `rows` rows (keeping its content).
void reserve_rows(Corpus& c, std::size_t rows, std::size_t channels) {
  const auto n = static_cast<Eigen::Index>(rows);
  c.scan.resize(rows);
  c.swipe.resize(rows);
  c.t.resize(rows);
  c.line.resize(rows);
  c.hand.conservativeResize(n, 2);
  c.state.conservativeResize(n, 2);
  c.z.conservativeResize(n, static_cast<Eigen::Index>(channels));
}

// Writes the generator's rows into `out` from row `row` on (space already reserved); returns the
// next free row.
std::size_t fill_rows(SwipeGenerator& gen, Corpus& out, std::size_t row) {
  LogRow r;
  while (gen.next(r)) {
    const auto i = static_cast<Eigen::Index>(row);
    out.scan[row] = r.scan;
    out.swipe[row] = r.swipe;
    out.t[row] = r.t;
    out.hand(i, 0) = r.hand.x;
    out.hand(i, 1) = r.hand.y;
    out.state(i, 0) = r.state->x;
    out.state(i, 1) = r.state->y;
    out.z.row(i) = r.z.transpose();
    out.line[row] = row + 2;  // the CSV header is line 1
    ++row;
  }
  return row;
}

}  // namespace

std::uint64_t drift_seed(std::uint64_t run_seed) { return derive_seed(run_seed, kStreamDrift, 0xDA7B); }

DayDrift DayDrift::draw(const DriftConfig& c) {
  DayDrift d;
  for (auto& g : d.gauge_gain) g.fill(1.0);
  if (!(c.level > 0)) return d;
  // Fixed draw order, so a day's changes scale with the level and nothing else.
  Rng rng(derive_seed(c.seed, kStreamDrift));
  std::normal_distribution<double> n(0.0, 1.0);
  const double D = c.level;
  d.squeeze = std::max(0.5, 1.0 + D * c.squeeze * n(rng));
  d.feature_size = std::max(0.5, 1.0 + D * c.feature_size * n(rng));
  d.feature_stiffness = std::max(0.2, 1.0 + D * c.feature_stiffness * n(rng));
  for (int f = 0; f < kFingers; ++f)
    for (int k = 0; k < kGauges; ++k) {
      const auto fi = static_cast<std::size_t>(f), ki = static_cast<std::size_t>(k);
      d.gauge_gain[fi][ki] = std::max(0.2, 1.0 + D * c.gauge_gain * n(rng));
      d.gauge_offset[fi][ki] = D * c.gauge_offset * n(rng);
    }
  return d;
}

nlohmann::json DayDrift::to_json() const {
  nlohmann::json j = {{"squeeze", squeeze}, {"feature_size", feature_size}, {"feature_stiffness", feature_stiffness}};
  for (int f = 0; f < kFingers; ++f) {
    const auto fi = static_cast<std::size_t>(f);
    const std::string name = sensor_name(static_cast<Finger>(f));
    j["gauge_gain"][name] = gauge_gain[fi];
    j["gauge_offset_rms_units"][name] = gauge_offset[fi];
  }
  return j;
}

std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t a, std::uint64_t b, std::uint64_t c) {
  std::uint64_t h = splitmix64(seed ^ 0x68617074696c6f63ULL);  // "hapticloc"
  h = splitmix64(h ^ a);
  h = splitmix64(h ^ b);
  return splitmix64(h ^ c);
}

// ---------------------------------------------------------------------------------------------
SwipeGenerator::SwipeGenerator(const SwipeSimulator& sim, const SwipeRequest& request, Rng& rng)
    : sim_(&sim), request_(request), rng_(rng()) {
  const auto& cfg = sim.config();
  const auto& noise = cfg.noise;
  samples_ = request.samples > 0 ? request.samples : cfg.protocol.samples_per_swipe;
  std::normal_distribution<double> normal(0.0, 1.0);
  // Per-swipe conditions (Section III-A): the torque controller squeezes each finger slightly more
  // or less this swipe; at feature edges each fingertip stays on or slides off this swipe.
  std::bernoulli_distribution stay(noise.edge_stay_probability);
  for (int f = 0; f < kFingers; ++f) {
    squeeze_[static_cast<std::size_t>(f)] =
        std::clamp(1.0 + noise.squeeze_sigma * normal(rng_), 0.5, 1.5) * sim.drift().squeeze;
    edge_state_[static_cast<std::size_t>(f)] = stay(rng_) ? -1 : +1;
  }
  lateral_ = noise.lateral_offset_sigma * normal(rng_);
  start_error_ = noise.start_sigma * normal(rng_);
  x_ = request.start.x + start_error_;
  wander_ = noise.wander_sigma * normal(rng_);
}

bool SwipeGenerator::next(LogRow& row, SampleTruth* truth) {
  if (k_ >= samples_) return false;
  const auto& cfg = sim_->config();
  const auto& noise = cfg.noise;
  std::normal_distribution<double> normal(0.0, 1.0);
  // Stick-slip (Fig. 5b): the arm lags its commanded ramp by an AR(1) amount, so the distance
  // between samples is irregular while the swipe as a whole keeps its length. The hand never moves
  // backwards (a stuck joint only stops it).
  const double spacing = cfg.protocol.sample_spacing;
  const double rho = noise.stick_slip_corr;
  const double lag_sigma = noise.stick_slip * spacing / std::sqrt(2.0 * (1.0 - rho));
  double step = spacing;
  if (k_ > 0) {
    lag_ = rho * lag_ + lag_sigma * std::sqrt(1.0 - rho * rho) * normal(rng_);
    const double target = request_.start.x + start_error_ + k_ * spacing + lag_;
    step = std::max(target - x_, 0.15 * spacing);
    x_ += step;
    // Lateral wander: Ornstein-Uhlenbeck in distance travelled.
    const double a = std::exp(-step / noise.wander_length);
    wander_ = a * wander_ + noise.wander_sigma * std::sqrt(1.0 - a * a) * normal(rng_);
  }
  const double dt = sim_->sample_period();
  const Point2 state{x_, request_.start.y + lateral_ + wander_};
  row.scan = request_.scan;
  row.swipe = request_.swipe;
  row.t = request_.t0 + k_ * dt;
  row.hand = state + cfg.protocol.base_offset;
  row.state = state;
  row.line = 0;
  row.z.resize(static_cast<Eigen::Index>(sim_->channels().size()));
  const Point2 shifted = state + request_.material_shift;
  const Point2 position = shifted + sim_->edge_drag_weight(shifted) * request_.edge_drag;
  sim_->measure(position, step / dt, squeeze_, edge_state_, &rng_, row.z.data(), truth);
  ++k_;
  return true;
}

// ---------------------------------------------------------------------------------------------
SwipeSimulator::SwipeSimulator(SimConfig config, std::uint64_t seed)
    : config_(std::move(config)),
      seed_(seed),
      drift_(DayDrift::draw(config_.drift)),
      material_(make_material(config_, seed, drift_)),
      hand_(config_.hand),
      channels_(make_channels()) {}

double SwipeSimulator::sample_period() const { return config_.protocol.sample_spacing / config_.protocol.speed; }

void SwipeSimulator::measure(Point2 pos, double speed, const std::array<double, kFingers>& squeeze,
                             const std::array<int, kFingers>& edge_state, Rng* rng, double* z,
                             SampleTruth* truth) const {
  const Feature& feature = material_.feature();
  const auto& noise = config_.noise;
  std::normal_distribution<double> normal(0.0, 1.0);
  std::array<double, kFingers> heights{};
  for (int fi = 0; fi < kFingers; ++fi) {
    const auto f = static_cast<Finger>(fi);
    const auto i = static_cast<std::size_t>(fi);
    Point2 tip = pos + hand_.offset(f);
    // Edge slip (Section III-A, Fig. 10): a fingertip skirting the rim is pushed sideways, outward
    // (slides off, +1) or inward (stays on, -1), by an amount that peaks on the rim and grows with
    // how tangentially the finger passes it.
    if (edge_state[i] != 0 && noise.edge_slip > 0) {
      const Point2 d = tip - feature.center;
      const double r = norm(d);
      const double u = (r - feature.edge_radius) / feature.edge_band;
      if (std::abs(u) < 1.0 && r > 1e-9) {
        const double c = std::cos(0.5 * std::numbers::pi * u);
        tip.y += edge_state[i] * noise.edge_slip * c * c * (d.y / r);
      }
    }
    SurfacePoint s = hand_.contact(material_, tip);
    // A harder squeeze flattens a flexible feature (the horizontal lines of Fig. 5c, 5d).
    const double flatten = std::max(0.0, 1.0 - feature.flex * (squeeze[i] - 1.0));
    s.height *= flatten;
    s.gradient = flatten * s.gradient;
    heights[i] = s.height;
    auto g = hand_.gauges(f, hand_.load(s, squeeze[i], speed));
    // Day B: each load-cell channel's zero and gain have moved since the map was trained.
    for (int k = 0; k < kGauges; ++k) {
      const auto ki = static_cast<std::size_t>(k);
      g[ki] = drift_.gauge_gain[i][ki] * g[ki] + drift_.gauge_offset[i][ki] * hand_.gauge_rms(f);
    }
    if (rng) {
      const double sigma = noise.tactile_sigma * hand_.gauge_rms(f);
      for (double& v : g) v += sigma * normal(*rng);
    }
    normalize_unit(g);  // R2 normalizes each load cell's 8-vector every timestep (Section II-A)
    for (int k = 0; k < kGauges; ++k) z[kProp + fi * kGauges + k] = g[static_cast<std::size_t>(k)];
    if (truth) {
      truth->contact[i] = tip;
      truth->height[i] = s.height;
      truth->squeeze[i] = squeeze[i];
      truth->edge_state[i] = edge_state[i];
    }
  }
  const auto d = hand_.distances(heights, squeeze);
  for (int k = 0; k < kProp; ++k)
    z[k] = d[static_cast<std::size_t>(k)] + (rng ? noise.prop_sigma * normal(*rng) : 0.0);
  if (truth) truth->material_position = pos;
}

double SwipeSimulator::edge_drag_weight(Point2 pos) const {
  const Feature& feature = material_.feature();
  const double half_width = feature.edge_band + config_.hand.tip_radius;
  double w = 0.0;
  for (int fi = 0; fi < kFingers; ++fi) {
    const double u = (norm(pos + hand_.offset(static_cast<Finger>(fi)) - feature.center) - feature.edge_radius) / half_width;
    if (std::abs(u) < 1.0) w = std::max(w, std::pow(std::cos(0.5 * std::numbers::pi * u), 2));
  }
  return w;
}

Measurement SwipeSimulator::noise_free(Point2 state) const {
  Measurement z(kChannels);
  measure(state, 0.0, {drift_.squeeze, drift_.squeeze}, {0, 0}, nullptr, z.data(), nullptr);
  return z;
}

Sidecar SwipeSimulator::sidecar(const std::string& scan_kind) const {
  Sidecar s;
  s.unit = "inch";
  s.feature = feature().name;
  s.feature_center = feature().center;
  s.feature_radius = feature().outer_radius;
  s.swipe_direction = {1.0, 0.0};
  // Sensor positions within the feature's extent plus the contact-patch radius touch the feature.
  s.on_feature.discs.push_back({feature().center, feature().outer_radius + config_.hand.tip_radius});
  s.hand = hand_.geometry();
  s.extra = nlohmann::json::object();
  s.extra["simulator"] = to_json(config_);
  s.extra["seed"] = seed_;
  s.extra["scan_kind"] = scan_kind;
  if (config_.drift.level > 0) s.extra["drift"] = drift_.to_json();
  return s;
}

void SwipeSimulator::append_swipe(const SwipeRequest& request, Rng& rng, Corpus& out) const {
  if (out.size() == 0 && out.channels.empty()) out.channels = channels_;
  if (out.channels != channels_) throw ConfigError("append_swipe: corpus channels differ from the simulator's");
  SwipeGenerator gen(*this, request, rng);
  const std::size_t row = out.size();
  reserve_rows(out, row + static_cast<std::size_t>(gen.remaining()), channels_.size());
  fill_rows(gen, out, row);
}

Corpus SwipeSimulator::training_corpus() const {
  const auto& p = config_.protocol;
  Corpus c;
  c.source = "simulated:" + feature().name + ":seed=" + std::to_string(seed_) + ":train";
  c.channels = channels_;
  c.sidecar = sidecar("train");
  const std::size_t total = static_cast<std::size_t>(p.train_scans) * static_cast<std::size_t>(p.swipes_per_scan) *
                            static_cast<std::size_t>(p.samples_per_swipe);
  reserve_rows(c, total, channels_.size());
  std::size_t row = 0;
  const double x0 = 0.5 * (p.patch_size - (p.samples_per_swipe - 1) * p.sample_spacing);
  const double y0 = 0.5 * (p.patch_size - (p.swipes_per_scan - 1) * p.swipe_spacing);
  std::normal_distribution<double> normal(0.0, 1.0);
  double t = 0.0;
  for (int scan = 0; scan < p.train_scans; ++scan) {
    Rng scan_rng(derive_seed(seed_, kStreamTrain, static_cast<std::uint64_t>(scan), 0xffff));
    std::uniform_real_distribution<double> jitter(-p.scan_offset_jitter, p.scan_offset_jitter);
    const double offset = p.scan_offset_jitter > 0 ? jitter(scan_rng) : 0.0;
    for (int j = 0; j < p.swipes_per_scan; ++j) {
      Rng rng(derive_seed(seed_, kStreamTrain, static_cast<std::uint64_t>(scan), static_cast<std::uint64_t>(j)));
      SwipeRequest req;
      req.start = {x0, y0 + j * p.swipe_spacing + offset};
      req.scan = scan;
      req.swipe = j;
      req.t0 = t;
      // The material shifts a little in the jig between swipes: recorded states are off (Section III-A).
      const double s = config_.noise.material_shift_sigma;
      req.material_shift = {s * normal(rng), s * normal(rng)};
      const double e = config_.noise.edge_drag_sigma;  // the finger drags the material at the rim
      req.edge_drag = {e * normal(rng), e * normal(rng)};
      SwipeGenerator gen(*this, req, rng);
      row = fill_rows(gen, c, row);
      t += p.samples_per_swipe * sample_period() + p.return_time;
    }
  }
  return c;
}

Corpus SwipeSimulator::test_corpus() const {
  const auto& p = config_.protocol;
  Corpus c;
  c.source = "simulated:" + feature().name + ":seed=" + std::to_string(seed_) + ":test";
  c.channels = channels_;
  c.sidecar = sidecar("test");
  const double x0 = 0.5 * (p.patch_size - (p.samples_per_swipe - 1) * p.sample_spacing);
  std::normal_distribution<double> normal(0.0, 1.0);
  double t = 0.0;
  // Laterally centred on the feature: the band of thumb lines from which a fingertip's centre line
  // crosses it (as in the paper's insertion tasks, where the start is constrained so the fingers pass
  // over the feature; lines that only graze it with the edge of the contact patch are left out).
  // Auto spacing (0) spreads the swipes over it.
  const double reach = feature().outer_radius;
  const double oi = config_.hand.index_offset.y, om = config_.hand.middle_offset.y;
  const double lo = feature().center.y - std::max(oi, om) - reach;
  const double hi = feature().center.y - std::min(oi, om) + reach;
  const double spacing = p.test_swipe_spacing > 0 ? p.test_swipe_spacing
                                                  : (p.test_swipes > 1 ? (hi - lo) / (p.test_swipes - 1) : 0.0);
  for (int j = 0; j < p.test_swipes; ++j) {
    Rng rng(derive_seed(seed_, kStreamTest, static_cast<std::uint64_t>(j)));
    SwipeRequest req;
    req.start = {x0, 0.5 * (lo + hi) + (j - 0.5 * (p.test_swipes - 1)) * spacing};
    req.scan = p.train_scans;  // the test scan follows the training scans
    req.swipe = j;
    req.t0 = t;
    const double s = config_.noise.test_material_shift_sigma;
    req.material_shift = {s * normal(rng), s * normal(rng)};
    const double e = config_.noise.test_edge_drag_sigma;
    req.edge_drag = {e * normal(rng), e * normal(rng)};
    append_swipe(req, rng, c);
    t += p.samples_per_swipe * sample_period() + p.return_time;
  }
  return c;
}

SimulatedData simulate(const SimConfig& config, std::uint64_t seed) {
  const SwipeSimulator sim(config, seed);
  return {sim.training_corpus(), sim.test_corpus()};
}

}  // namespace hapticloc::sim
