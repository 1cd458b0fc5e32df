#include "hapticloc/sim/sim_config.hpp"

#include <cmath>
#include <limits>
#include <set>

#include <fstream>
#include <sstream>

#include "hapticloc/core/error.hpp"
#include "hapticloc/io/sidecar.hpp"
#include "hapticloc/sim/feature.hpp"

namespace hapticloc::sim {
namespace {

// Each section's fields are listed once; to_json, from_json and validation all walk these lists.
template <class C, class F>
void visit(C& c, F&& f, ProtocolConfig*) {
  f("patch_size", c.patch_size);
  f("train_scans", c.train_scans);
  f("swipes_per_scan", c.swipes_per_scan);
  f("swipe_spacing", c.swipe_spacing);
  f("scan_offset_jitter", c.scan_offset_jitter);
  f("samples_per_swipe", c.samples_per_swipe);
  f("sample_spacing", c.sample_spacing);
  f("speed", c.speed);
  f("return_time", c.return_time);
  f("test_swipes", c.test_swipes);
  f("test_swipe_spacing", c.test_swipe_spacing);
  f("base_offset", c.base_offset);
}
template <class C, class F>
void visit(C& c, F&& f, HandConfig*) {
  f("squeeze_force", c.squeeze_force);
  f("tip_radius", c.tip_radius);
  f("index_offset", c.index_offset);
  f("middle_offset", c.middle_offset);
  f("index_gap", c.index_gap);
  f("middle_gap", c.middle_gap);
  f("index_lateral_gain", c.index_lateral_gain);
  f("middle_lateral_gain", c.middle_lateral_gain);
  f("compliance", c.compliance);
  f("cap_radius", c.cap_radius);
  f("cap_radius_along", c.cap_radius_along);
  f("damping", c.damping);
  f("gauge_offset", c.gauge_offset);
  f("gauge_nonlinearity", c.gauge_nonlinearity);
  f("calibration_seed", c.calibration_seed);
}
template <class C, class F>
void visit(C& c, F&& f, MaterialConfig*) {
  f("friction", c.friction);
  f("friction_variation", c.friction_variation);
  f("stiffness_variation", c.stiffness_variation);
  f("variation_waves", c.variation_waves);
  f("wavelength_min", c.wavelength_min);
  f("wavelength_max", c.wavelength_max);
}
template <class C, class F>
void visit(C& c, F&& f, NoiseConfig*) {
  f("prop_sigma", c.prop_sigma);
  f("tactile_sigma", c.tactile_sigma);
  f("squeeze_sigma", c.squeeze_sigma);
  f("stick_slip", c.stick_slip);
  f("stick_slip_corr", c.stick_slip_corr);
  f("wander_sigma", c.wander_sigma);
  f("wander_length", c.wander_length);
  f("lateral_offset_sigma", c.lateral_offset_sigma);
  f("start_sigma", c.start_sigma);
  f("material_shift_sigma", c.material_shift_sigma);
  f("test_material_shift_sigma", c.test_material_shift_sigma);
  f("edge_drag_sigma", c.edge_drag_sigma);
  f("test_edge_drag_sigma", c.test_edge_drag_sigma);
  f("edge_slip", c.edge_slip);
  f("edge_stay_probability", c.edge_stay_probability);
}
template <class C, class F>
void visit(C& c, F&& f, DriftConfig*) {
  f("level", c.level);
  f("seed", c.seed);
  f("gauge_offset", c.gauge_offset);
  f("gauge_gain", c.gauge_gain);
  f("squeeze", c.squeeze);
  f("feature_size", c.feature_size);
  f("feature_stiffness", c.feature_stiffness);
}

template <class S>
nlohmann::json section_to_json(const S& s) {
  nlohmann::json j = nlohmann::json::object();
  visit(s, [&](const char* key, const auto& v) {
    if constexpr (std::is_same_v<std::decay_t<decltype(v)>, Point2>) j[key] = {v.x, v.y};
    else j[key] = v;
  }, static_cast<S*>(nullptr));
  return j;
}

template <class S>
void section_from_json(const nlohmann::json& j, const std::string& name, S& s) {
  if (!j.is_object()) throw ConfigError("simulator config: '" + name + "' must be an object");
  std::set<std::string> known;
  visit(s, [&](const char* key, auto& v) {
    known.insert(key);
    if (!j.contains(key)) return;
    const auto& x = j.at(key);
    const std::string where = "simulator config: '" + name + "." + key + "'";
    using T = std::decay_t<decltype(v)>;
    if constexpr (std::is_same_v<T, Point2>) {
      if (!x.is_array() || x.size() != 2 || !x[0].is_number() || !x[1].is_number())
        throw ConfigError(where + " must be [x, y]");
      v = {x[0].get<double>(), x[1].get<double>()};
    } else if constexpr (std::is_floating_point_v<T>) {
      if (!x.is_number()) throw ConfigError(where + " must be a number");
      v = x.get<double>();
    } else {
      if (!x.is_number_integer()) throw ConfigError(where + " must be an integer");
      // Range first: get<T>() of a value that does not fit T would wrap silently.
      const bool negative = !x.is_number_unsigned() && x.get<long long>() < 0;
      if constexpr (std::is_unsigned_v<T>) {
        if (negative) throw ConfigError(where + " must be non-negative");
        if (x.get<unsigned long long>() > std::numeric_limits<T>::max()) throw ConfigError(where + " is out of range");
        v = static_cast<T>(x.get<unsigned long long>());
      } else {
        if (negative ? x.get<long long>() < std::numeric_limits<T>::min()
                     : x.get<unsigned long long>() > static_cast<unsigned long long>(std::numeric_limits<T>::max()))
          throw ConfigError(where + " is out of range");
        v = static_cast<T>(x.get<long long>());
      }
    }
  }, static_cast<S*>(nullptr));
  for (const auto& [key, value] : j.items())
    if (!known.count(key)) throw ConfigError("simulator config: unknown key '" + name + "." + key + "'");
}

constexpr double kMaxValue = 1e6;     // any real parameter
constexpr int kMaxCount = 100000;     // any protocol count
constexpr double kMaxRows = 1e7;      // rows of one simulation (~1.5 GB of corpus at 19 channels)
constexpr int kMaxWaves = 1000;       // plane waves per material field (cost per sample)

void require(bool ok, const std::string& what) {
  if (!ok) throw ConfigError("simulator config: " + what);
}

}  // namespace

void validate(const SimConfig& c) {
  feature_by_name(c.feature);
  // Every real-valued parameter must be finite.
  auto finite = [](const char* section, const auto& s, auto* tag) {
    visit(s, [&](const char* key, const auto& v) {
      using T = std::decay_t<decltype(v)>;
      bool ok = true;
      if constexpr (std::is_same_v<T, Point2>) ok = std::isfinite(v.x) && std::isfinite(v.y);
      else if constexpr (std::is_floating_point_v<T>) ok = std::isfinite(v);
      require(ok, std::string(section) + "." + key + " must be finite");
      bool small = true;
      if constexpr (std::is_same_v<T, Point2>) small = std::fabs(v.x) <= kMaxValue && std::fabs(v.y) <= kMaxValue;
      else if constexpr (std::is_floating_point_v<T>) small = std::fabs(v) <= kMaxValue;
      require(small, std::string(section) + "." + key + " must be within +-1e6");
    }, tag);
  };
  finite("protocol", c.protocol, static_cast<ProtocolConfig*>(nullptr));
  finite("hand", c.hand, static_cast<HandConfig*>(nullptr));
  finite("material", c.material, static_cast<MaterialConfig*>(nullptr));
  finite("noise", c.noise, static_cast<NoiseConfig*>(nullptr));
  finite("drift", c.drift, static_cast<DriftConfig*>(nullptr));

  const auto& p = c.protocol;
  require(p.patch_size > 0, "protocol.patch_size must be > 0");
  require(p.train_scans >= 1, "protocol.train_scans must be >= 1");
  require(p.swipes_per_scan >= 1, "protocol.swipes_per_scan must be >= 1");
  require(p.swipe_spacing > 0, "protocol.swipe_spacing must be > 0");
  require(p.scan_offset_jitter >= 0, "protocol.scan_offset_jitter must be >= 0");
  require(p.samples_per_swipe >= 2, "protocol.samples_per_swipe must be >= 2");
  require(p.sample_spacing > 0, "protocol.sample_spacing must be > 0");
  require(p.speed > 0, "protocol.speed must be > 0");
  require(p.return_time >= 0, "protocol.return_time must be >= 0");
  require(p.test_swipes >= 1, "protocol.test_swipes must be >= 1");
  require(p.test_swipe_spacing >= 0, "protocol.test_swipe_spacing must be >= 0 (0: auto)");
  // Sizes bound the run's time and memory (docs/simulator.md, limits).
  require(p.train_scans <= kMaxCount && p.swipes_per_scan <= kMaxCount && p.samples_per_swipe <= kMaxCount &&
              p.test_swipes <= kMaxCount,
          "protocol counts must be <= 100000 each");
  const double rows = (static_cast<double>(p.train_scans) * p.swipes_per_scan + p.test_swipes) * p.samples_per_swipe;
  require(rows <= kMaxRows, "the protocol simulates " + std::to_string(static_cast<long long>(rows)) +
                                " rows, more than the limit of 10,000,000 (train_scans * swipes_per_scan + "
                                "test_swipes) * samples_per_swipe");
  require(c.material.variation_waves <= kMaxWaves, "material.variation_waves must be <= 1000");
  const auto& h = c.hand;
  require(h.squeeze_force > 0, "hand.squeeze_force must be > 0");
  require(h.tip_radius > 0, "hand.tip_radius must be > 0");
  require(h.index_offset.y != h.middle_offset.y, "hand.index_offset and hand.middle_offset must differ laterally");
  require(h.index_gap > 0 && h.middle_gap > 0, "hand.index_gap and hand.middle_gap must be > 0");
  require(h.compliance >= 0 && h.cap_radius >= 0 && h.cap_radius_along >= 0 && h.damping >= 0 && h.gauge_offset >= 0 &&
              h.gauge_nonlinearity >= 0,
          "hand.compliance, cap_radius, cap_radius_along, damping, gauge_offset, gauge_nonlinearity must be >= 0");
  const auto& m = c.material;
  require(m.friction >= 0, "material.friction must be >= 0");
  require(m.friction_variation >= 0 && m.stiffness_variation >= 0, "material variations must be >= 0");
  require(m.variation_waves >= 0, "material.variation_waves must be >= 0");
  require(m.wavelength_min > 0 && m.wavelength_max >= m.wavelength_min,
          "material.wavelength_min must be > 0 and <= wavelength_max");
  const auto& n = c.noise;
  require(n.prop_sigma >= 0 && n.tactile_sigma >= 0 && n.squeeze_sigma >= 0 && n.stick_slip >= 0 &&
              n.wander_sigma >= 0 && n.lateral_offset_sigma >= 0 && n.start_sigma >= 0 &&
              n.material_shift_sigma >= 0 && n.test_material_shift_sigma >= 0 && n.edge_slip >= 0 &&
              n.edge_drag_sigma >= 0 && n.test_edge_drag_sigma >= 0,
          "noise sigmas must be >= 0");
  require(n.stick_slip_corr >= 0 && n.stick_slip_corr < 1, "noise.stick_slip_corr must be in [0, 1)");
  require(n.wander_length > 0, "noise.wander_length must be > 0");
  require(n.edge_stay_probability >= 0 && n.edge_stay_probability <= 1,
          "noise.edge_stay_probability must be in [0, 1]");
  const auto& d = c.drift;
  require(d.level >= 0 && d.level <= 100, "drift.level must be in [0, 100]");
  require(d.gauge_offset >= 0 && d.gauge_gain >= 0 && d.squeeze >= 0 && d.feature_size >= 0 && d.feature_stiffness >= 0,
          "drift magnitudes must be >= 0");
}

nlohmann::json to_json(const SimConfig& c) {
  return {{"feature", c.feature},
          {"protocol", section_to_json(c.protocol)},
          {"hand", section_to_json(c.hand)},
          {"material", section_to_json(c.material)},
          {"noise", section_to_json(c.noise)},
          {"drift", section_to_json(c.drift)}};
}

SimConfig sim_config_from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw ConfigError("simulator config must be a JSON object");
  SimConfig c;
  for (const auto& [key, value] : j.items()) {
    if (key == "feature") {
      if (!value.is_string()) throw ConfigError("simulator config: 'feature' must be a string");
      c.feature = value.get<std::string>();
    } else if (key == "protocol") {
      section_from_json(value, key, c.protocol);
    } else if (key == "hand") {
      section_from_json(value, key, c.hand);
    } else if (key == "material") {
      section_from_json(value, key, c.material);
    } else if (key == "noise") {
      section_from_json(value, key, c.noise);
    } else if (key == "drift") {
      section_from_json(value, key, c.drift);
    } else {
      throw ConfigError("simulator config: unknown key '" + key + "'");
    }
  }
  return c;
}

SimConfig sim_config_from_text(const std::string& text, const std::string& source) {
  const nlohmann::json j = parse_json(text, source);  // InputError naming the source
  try {
    SimConfig c = sim_config_from_json(j);
    validate(c);
    return c;
  } catch (const ConfigError& e) {
    throw InputError(source, 0, "", e.what());
  }
}

SimConfig read_sim_config(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "", "cannot open the simulator config");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(path, 0, "", "cannot read the simulator config");
  return sim_config_from_text(ss.str(), path);
}

}  // namespace hapticloc::sim
