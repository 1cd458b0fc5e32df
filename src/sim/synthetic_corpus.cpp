#include "hapticloc/sim/synthetic_corpus.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "hapticloc/core/error.hpp"
#include "hapticloc/io/atomic_file.hpp"
#include "hapticloc/sim/swipe_simulator.hpp"

namespace hapticloc::sim {
namespace {

constexpr std::uint64_t kStreamFields = 10, kStreamTrain = 11, kStreamTest = 12;
constexpr int kWaves = 4;               // plane waves per channel field
constexpr double kAmplitude = 0.3;      // field amplitude (the paper's unit tactile 8-vectors: ~0.35)
constexpr double kLineRatio = 9.0;      // line spacing / sample spacing of the raster (paper: 0.1 / 0.011)
constexpr int kSwipesPerScan = 23;      // as the paper's scans
const Point2 kBaseOffset{-14.6, 3.2};   // material origin in the robot base frame, as the simulator's

struct Wave {
  double kx, ky, phase, amplitude;
};

// A smooth random field: a few plane waves with wavelengths of 0.5-2 in (the simulator's material
// variation is 0.6-2 in), so neighbouring states have similar measurements but the map is not flat.
struct Field {
  std::array<Wave, kWaves> waves{};
  double at(Point2 p) const {
    double v = 0.0;
    for (const auto& w : waves) v += w.amplitude * std::cos(w.kx * p.x + w.ky * p.y + w.phase);
    return v;
  }
};

Field random_field(Rng& rng) {
  std::uniform_real_distribution<double> angle(0.0, 2.0 * std::numbers::pi), wavelength(0.5, 2.0), amp(0.5, 1.0);
  Field f;
  for (auto& w : f.waves) {
    const double a = angle(rng), k = 2.0 * std::numbers::pi / wavelength(rng);
    w = {k * std::cos(a), k * std::sin(a), angle(rng), kAmplitude * amp(rng) / std::sqrt(double{kWaves})};
  }
  return f;
}

// The generator's fixed "physics": one field per channel, the feature and the sensor offsets.
struct Model {
  Point2 center;
  double radius = 0.0;                   // feature radius, inches
  std::vector<Point2> offsets;           // per tactile sensor, from the thumb (Eq. 11)
  std::vector<Field> prop, tact;         // tact: sensor-major
  std::vector<double> prop_gain;         // feature height seen by proprio channel i
  std::vector<double> tact_height, tact_gx, tact_gy;  // per tactile channel: response to h and grad h
  std::size_t per_sensor = 0;

  // Feature height (1 - s^2)^2, s = |p - c| / r, and its gradient times r (dimensionless).
  void feature(Point2 p, double& h, double& gx, double& gy) const {
    const Point2 d = p - center;
    const double s2 = (d.x * d.x + d.y * d.y) / (radius * radius);
    h = gx = gy = 0.0;
    if (s2 >= 1.0) return;
    h = (1.0 - s2) * (1.0 - s2);
    gx = -4.0 * (1.0 - s2) * d.x / radius;
    gy = -4.0 * (1.0 - s2) * d.y / radius;
  }
};

Model make_model(const SyntheticCorpusConfig& c, std::uint64_t seed) {
  Rng rng(derive_seed(seed, kStreamFields));
  Model m;
  const double small = std::min(c.extent_x, c.extent_y);
  m.center = {0.5 * c.extent_x, 0.5 * c.extent_y};
  m.radius = std::min(0.35, 0.15 * small);
  // Sensors on a circle around the thumb, the first on +y (like the middle fingertip), close enough
  // that every sensor crosses the feature somewhere on the patch (the on/off model needs both cases).
  const double r = std::min(0.3, 0.2 * small);
  for (std::size_t j = 0; j < c.tactile_sensors; ++j) {
    const double a = 0.5 * std::numbers::pi + 2.0 * std::numbers::pi * static_cast<double>(j) /
                                                  static_cast<double>(c.tactile_sensors);
    m.offsets.push_back({r * std::cos(a), r * std::sin(a)});
  }
  m.per_sensor = c.channels_per_sensor;
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> gain(0.2, 0.5);
  for (std::size_t i = 0; i < c.proprio_channels; ++i) {
    m.prop.push_back(random_field(rng));
    m.prop_gain.push_back((i % 2 == 0 ? 1.0 : -1.0) * gain(rng));
  }
  for (std::size_t i = 0; i < c.tactile_sensors * c.channels_per_sensor; ++i) {
    m.tact.push_back(random_field(rng));
    m.tact_height.push_back(0.5 * normal(rng));
    m.tact_gx.push_back(0.15 * normal(rng));
    m.tact_gy.push_back(0.15 * normal(rng));
  }
  return m;
}

ChannelLayout make_channels(const SyntheticCorpusConfig& c) {
  std::vector<std::string> names;
  for (std::size_t i = 0; i < c.proprio_channels; ++i) names.push_back("prop.c" + std::to_string(i));
  for (std::size_t j = 0; j < c.tactile_sensors; ++j)
    for (std::size_t k = 0; k < c.channels_per_sensor; ++k)
      names.push_back("tact.s" + std::to_string(j) + "." + std::to_string(k));
  return ChannelLayout(std::move(names));
}

Sidecar make_sidecar(const SyntheticCorpusConfig& c, const Model& m, std::uint64_t seed, const std::string& kind) {
  Sidecar s;
  s.unit = c.unit;
  s.feature = "disc";
  s.feature_center = m.center;
  s.feature_radius = m.radius;
  // A sensor within the feature's radius (plus a fifth, the kernel's reach) sees it.
  s.on_feature.discs.push_back({m.center, 1.2 * m.radius});
  HandGeometry hand;
  for (std::size_t j = 0; j < m.offsets.size(); ++j) hand.sensor_offsets["s" + std::to_string(j)] = m.offsets[j];
  s.hand = hand;
  s.extra["generator"] = {{"name", "synthetic"},
                          {"extent", {c.extent_x, c.extent_y}},
                          {"pairs", c.pairs},
                          {"proprio_channels", c.proprio_channels},
                          {"tactile_sensors", c.tactile_sensors},
                          {"channels_per_sensor", c.channels_per_sensor},
                          {"value_scale", c.value_scale},
                          {"value_offset", c.value_offset},
                          {"noise", c.noise}};
  s.extra["seed"] = seed;
  s.extra["scan_kind"] = kind;
  return s;
}

// Measurement at thumb state x into z (layout order), with noise from rng.
void measure(const SyntheticCorpusConfig& c, const Model& m, Point2 x, Rng& rng, double* z) {
  std::normal_distribution<double> noise(0.0, c.noise > 0.0 ? c.noise : 1.0);
  auto finish = [&](double v) { return c.value_offset + c.value_scale * (v + (c.noise > 0.0 ? noise(rng) : 0.0)); };
  std::size_t out = 0;
  double h = 0.0, gx = 0.0, gy = 0.0;
  for (std::size_t i = 0; i < m.prop.size(); ++i) {
    // Finger-distance-like channels: the feature under one of the sensors pushes them apart.
    m.feature(x + m.offsets[i % m.offsets.size()], h, gx, gy);
    z[out++] = finish(m.prop[i].at(x) + m.prop_gain[i] * h);
  }
  for (std::size_t j = 0; j < m.offsets.size(); ++j) {
    const Point2 p = x + m.offsets[j];  // Eq. 11: the sensor sits at A(x) = x + o_j
    m.feature(p, h, gx, gy);
    for (std::size_t k = 0; k < m.per_sensor; ++k, ++out)
      z[out] = finish(m.tact[out - m.prop.size()].at(p) + m.tact_height[out - m.prop.size()] * h +
                      m.tact_gx[out - m.prop.size()] * gx + m.tact_gy[out - m.prop.size()] * gy);
  }
}

void resize(Corpus& c, std::size_t rows) {
  const auto n = static_cast<Eigen::Index>(rows);
  c.scan.resize(rows);
  c.swipe.resize(rows);
  c.t.resize(rows);
  c.line.resize(rows);
  c.hand.resize(n, 2);
  c.state.resize(n, 2);
  c.z.resize(n, static_cast<Eigen::Index>(c.channels.size()));
}

void set_row(Corpus& c, std::size_t i, long scan, long swipe, double t, Point2 x) {
  const auto r = static_cast<Eigen::Index>(i);
  c.scan[i] = scan;
  c.swipe[i] = swipe;
  c.t[i] = t;
  c.line[i] = i + 2;  // the CSV header is line 1
  c.state(r, 0) = x.x;
  c.state(r, 1) = x.y;
  c.hand(r, 0) = x.x + kBaseOffset.x;
  c.hand(r, 1) = x.y + kBaseOffset.y;
}

Sidecar scaled(Sidecar s, double f) {
  if (s.feature_center) s.feature_center = f * *s.feature_center;
  if (s.feature_radius) s.feature_radius = f * *s.feature_radius;
  for (auto& d : s.on_feature.discs) d = {f * d.center, f * d.radius};
  for (auto& b : s.on_feature.boxes) b = {f * b.x_min, f * b.y_min, f * b.x_max, f * b.y_max};
  if (s.hand)
    for (auto& [name, o] : s.hand->sensor_offsets) o = f * o;
  return s;
}

}  // namespace

void validate(const SyntheticCorpusConfig& c) {
  auto fail = [](const std::string& field, const std::string& why) {
    throw ConfigError("synthetic corpus: " + field + " " + why);
  };
  if (!(c.extent_x > 0.0) || !std::isfinite(c.extent_x)) fail("extent_x", "must be > 0 (inches)");
  if (!(c.extent_y > 0.0) || !std::isfinite(c.extent_y)) fail("extent_y", "must be > 0 (inches)");
  if (c.pairs < 2) fail("pairs", "must be at least 2");
  if (c.pairs > 100'000'000) fail("pairs", "must be at most 100,000,000");
  if (c.proprio_channels > 64) fail("proprio_channels", "must be at most 64");
  const std::size_t tact = c.tactile_sensors * c.channels_per_sensor;
  if (c.tactile_sensors == 0 || c.channels_per_sensor == 0) fail("tactile channels", "must be at least 1");
  if (tact > 64 || c.tactile_sensors > 64 || c.channels_per_sensor > 64)
    fail("tactile channels", "(sensors x channels per sensor) must be at most 64");
  (void)inches_per_unit(c.unit);  // ConfigError listing the valid units
  if (!std::isfinite(c.value_scale) || c.value_scale == 0.0) fail("value_scale", "must be finite and non-zero");
  if (!std::isfinite(c.value_offset)) fail("value_offset", "must be finite");
  if (!(c.noise >= 0.0) || !std::isfinite(c.noise)) fail("noise", "must be >= 0");
  if (c.test_swipes == 0) fail("test_swipes", "must be at least 1");
  if (!(c.sample_spacing > 0.0) || !std::isfinite(c.sample_spacing)) fail("sample_spacing", "must be > 0 (inches)");
  if (c.extent_x / c.sample_spacing > 1e6) fail("sample_spacing", "gives more than 10^6 samples per test swipe");
  if (!(c.speed > 0.0) || !std::isfinite(c.speed)) fail("speed", "must be > 0 (inches per second)");
}

SyntheticData synthetic_corpus(const SyntheticCorpusConfig& c, std::uint64_t seed) {
  validate(c);
  const Model m = make_model(c, seed);
  const ChannelLayout layout = make_channels(c);
  SyntheticData out;
  std::normal_distribution<double> normal(0.0, 1.0);

  // Training raster: lines along +x, kLineRatio times further apart than the samples along them.
  Corpus& tr = out.train;
  tr.source = "synthetic:seed=" + std::to_string(seed) + ":train";
  tr.channels = layout;
  tr.sidecar = make_sidecar(c, m, seed, "train");
  resize(tr, c.pairs);
  const double n = static_cast<double>(c.pairs);
  const auto per_line = static_cast<std::size_t>(
      std::clamp(std::ceil(std::sqrt(n * kLineRatio * c.extent_x / c.extent_y)), 2.0, n));
  const std::size_t lines = (c.pairs + per_line - 1) / per_line;
  const double dx = c.extent_x / static_cast<double>(per_line - 1);
  const double dy = lines > 1 ? c.extent_y / static_cast<double>(lines - 1) : 0.0;
  const double dt = dx / c.speed;
  double t = 0.0;
  std::size_t row = 0;
  for (std::size_t line = 0; line < lines; ++line) {
    Rng rng(derive_seed(seed, kStreamTrain, line));
    const double y = lines > 1 ? static_cast<double>(line) * dy : 0.5 * c.extent_y;
    const double wobble = 0.1 * (lines > 1 ? dy : dx) * normal(rng);  // per-swipe line error
    for (std::size_t i = 0; i < per_line && row < c.pairs; ++i, ++row) {
      const Point2 x{std::clamp(static_cast<double>(i) * dx + 0.25 * dx * normal(rng), 0.0, c.extent_x),
                     std::clamp(y + wobble + 0.05 * dx * normal(rng), 0.0, c.extent_y)};
      set_row(tr, row, static_cast<long>(line / kSwipesPerScan), static_cast<long>(line % kSwipesPerScan),
              t + static_cast<double>(i) * dt, x);
      measure(c, m, x, rng, tr.z.data() + row * layout.size());
    }
    t += static_cast<double>(per_line) * dt + 1.0;  // 1 s to return to the next line
  }

  // Test log: swipes over the band of thumb lines from which some sensor crosses the feature.
  Corpus& te = out.test;
  te.source = "synthetic:seed=" + std::to_string(seed) + ":test";
  te.channels = layout;
  te.sidecar = make_sidecar(c, m, seed, "test");
  double lo = m.center.y, hi = m.center.y;
  for (const Point2& o : m.offsets) {
    lo = std::min(lo, m.center.y - o.y - m.radius);
    hi = std::max(hi, m.center.y - o.y + m.radius);
  }
  lo = std::clamp(lo, 0.0, c.extent_y);
  hi = std::clamp(hi, 0.0, c.extent_y);
  const auto samples = static_cast<std::size_t>(std::floor(c.extent_x / c.sample_spacing)) + 1;
  resize(te, c.test_swipes * std::max<std::size_t>(samples, 2));
  const double tdt = c.sample_spacing / c.speed;
  row = 0;
  t = 0.0;
  for (std::size_t j = 0; j < c.test_swipes; ++j) {
    Rng rng(derive_seed(seed, kStreamTest, j));
    const double y = c.test_swipes > 1 ? lo + (hi - lo) * static_cast<double>(j) / static_cast<double>(c.test_swipes - 1)
                                       : 0.5 * (lo + hi);
    double wander = 0.0;
    for (std::size_t i = 0; i < std::max<std::size_t>(samples, 2); ++i, ++row) {
      wander = 0.9 * wander + 0.1 * c.sample_spacing * normal(rng);  // smooth lateral wander
      const Point2 x{std::min(static_cast<double>(i) * c.sample_spacing, c.extent_x), std::clamp(y + wander, 0.0, c.extent_y)};
      set_row(te, row, 0, static_cast<long>(j), t + static_cast<double>(i) * tdt, x);
      measure(c, m, x, rng, te.z.data() + row * layout.size());
    }
    t += static_cast<double>(samples) * tdt + 1.0;
  }
  return out;
}

void write_synthetic(const std::string& path, const Corpus& corpus, const std::string& unit) {
  const double to_unit = 1.0 / inches_per_unit(unit);
  Corpus c = corpus;
  c.hand *= to_unit;
  c.state *= to_unit;
  write_corpus(path, c);  // numbers as given; its sidecar says inch, replaced below
  Sidecar s = scaled(corpus.sidecar, to_unit);
  nlohmann::json j = sidecar_to_json(s);
  j["unit"] = unit;
  AtomicFile f(sidecar_path(path));
  f.stream() << j.dump(2) << '\n';
  f.commit();
}

}  // namespace hapticloc::sim
