#include "hapticloc/io/sidecar.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string_view>
#include <sstream>

#include "hapticloc/core/error.hpp"
#include "hapticloc/core/limits.hpp"
#include "hapticloc/io/atomic_file.hpp"

namespace hapticloc {

using nlohmann::json;

namespace {

const char* const kValidUnits = "inch, in, mm, cm, m";

// Keys with a meaning; everything else goes to Sidecar::extra untouched.
constexpr std::string_view kKnownKeys[] = {"unit",           "feature",    "feature_center", "feature_radius",
                                           "swipe_direction", "on_feature", "hand"};
bool is_known_key(std::string_view key) {
  for (const auto k : kKnownKeys)
    if (k == key) return true;
  return false;
}

char lower(char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; }

// Optimal string alignment distance (insertions, deletions, substitutions, transpositions), case-blind.
std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i)
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t cost = lower(a[i - 1]) == lower(b[j - 1]) ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && lower(a[i - 1]) == lower(b[j - 2]) && lower(a[i - 2]) == lower(b[j - 1]))
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[a.size()][b.size()];
}

// The known key an unknown one was probably meant to be, or empty: within 2 edits (1 for short keys).
std::string_view likely_key(std::string_view key) {
  if (key.size() > 64) return {};
  std::string_view best;
  std::size_t best_d = 3;
  for (const auto k : kKnownKeys) {
    const std::size_t limit = k.size() <= 4 ? 1 : 2;
    const std::size_t dist = edit_distance(key, k);
    if (dist <= limit && dist < best_d) {
      best = k;
      best_d = dist;
    }
  }
  return best;
}

class Parser {
 public:
  Parser(std::string source, double scale) : source_(std::move(source)), scale_(scale) {}

  [[noreturn]] void fail(const std::string& field, const std::string& reason) const {
    throw InputError(source_, 0, field, reason);
  }

  static std::string type_name(const json& v) { return v.type_name(); }

  double number(const json& v, const std::string& field) const {
    if (!v.is_number()) fail(field, std::string("expected a number, got ") + type_name(v));
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(field, "expected a finite number");
    return d;
  }
  double length(const json& v, const std::string& field) const { return scaled(true, number(v, field), field); }
  // Unit conversion can overflow a finite value (1e308 m); never hand out an infinite length, nor one
  // so large that differences of positions overflow or lose every digit.
  double scaled(bool is_length, double d, const std::string& field) const {
    if (!is_length) return d;  // a direction: any scale, normalized by the caller
    const double out = scale_ * d;
    if (!std::isfinite(out)) fail(field, "number out of range");
    if (std::fabs(out) > limits::kMaxCoordinate)
      fail(field, "length out of range: " + json(d).dump() + " is beyond the limit of 1e6 inches");
    return out;
  }
  double nonnegative_length(const json& v, const std::string& field) const {
    const double d = length(v, field);
    if (d < 0.0) fail(field, "expected a length >= 0, got " + v.dump());
    return d;
  }

  // A point is [x, y] or {"x": .., "y": ..}; `is_length` scales it to inches.
  Point2 point(const json& v, const std::string& field, bool is_length) const {
    const bool s = is_length;
    if (v.is_array()) {
      if (v.size() != 2) fail(field, "expected [x, y], got an array of " + std::to_string(v.size()));
      return {scaled(s, number(v[0], field + "[0]"), field + "[0]"), scaled(s, number(v[1], field + "[1]"), field + "[1]")};
    }
    if (v.is_object()) {
      if (!v.contains("x") || !v.contains("y")) fail(field, "expected {\"x\": .., \"y\": ..}");
      return {scaled(s, number(v["x"], field + ".x"), field + ".x"), scaled(s, number(v["y"], field + ".y"), field + ".y")};
    }
    fail(field, "expected [x, y], got " + type_name(v));
  }

  std::string string(const json& v, const std::string& field) const {
    if (!v.is_string()) fail(field, "expected a string, got " + type_name(v));
    return v.get<std::string>();
  }

  Region region(const json& v, const std::string& field) const {
    if (!v.is_object()) fail(field, "expected an object {\"discs\": [...], \"boxes\": [...]}, got " + type_name(v));
    Region r;
    for (const auto& [key, val] : v.items()) {
      const std::string f = field + "." + key;
      if (key != "discs" && key != "boxes") fail(f, "unknown key (expected 'discs' or 'boxes')");
      if (!val.is_array()) fail(f, "expected an array, got " + type_name(val));
      for (std::size_t i = 0; i < val.size(); ++i) {
        const std::string fi = f + "[" + std::to_string(i) + "]";
        const json& e = val[i];
        if (!e.is_object()) fail(fi, "expected an object, got " + type_name(e));
        if (key == "discs") {
          if (!e.contains("center")) fail(fi + ".center", "missing");
          if (!e.contains("radius")) fail(fi + ".radius", "missing");
          r.discs.push_back({point(e["center"], fi + ".center", true), nonnegative_length(e["radius"], fi + ".radius")});
        } else {
          Box2 b;
          const char* names[4] = {"x_min", "y_min", "x_max", "y_max"};
          double* dst[4] = {&b.x_min, &b.y_min, &b.x_max, &b.y_max};
          for (int k = 0; k < 4; ++k) {
            if (!e.contains(names[k])) fail(fi + "." + names[k], "missing");
            *dst[k] = length(e[names[k]], fi + "." + names[k]);
          }
          if (b.x_min > b.x_max) fail(fi, "x_min is greater than x_max");
          if (b.y_min > b.y_max) fail(fi, "y_min is greater than y_max");
          r.boxes.push_back(b);
        }
      }
    }
    return r;
  }

  HandGeometry hand(const json& v, const std::string& field) const {
    if (!v.is_object()) fail(field, "expected an object {\"sensor_offsets\": {...}}, got " + type_name(v));
    HandGeometry h;
    for (const auto& [key, val] : v.items()) {
      const std::string f = field + "." + key;
      if (key != "sensor_offsets") fail(f, "unknown key (expected 'sensor_offsets')");
      if (!val.is_object()) fail(f, "expected an object {\"<sensor>\": [dx, dy], ...}, got " + type_name(val));
      for (const auto& [sensor, off] : val.items()) h.sensor_offsets[sensor] = point(off, f + "." + sensor, true);
    }
    return h;
  }

 private:
  std::string source_;
  double scale_;
};

json point_json(Point2 p) { return json::array({p.x, p.y}); }

}  // namespace

double inches_per_unit(const std::string& unit) {
  if (unit == "inch" || unit == "in") return 1.0;
  if (unit == "mm") return 1.0 / 25.4;
  if (unit == "cm") return 1.0 / 2.54;
  if (unit == "m") return 1.0 / 0.0254;
  throw ConfigError("unknown length unit '" + unit + "' (valid units: " + kValidUnits + ")");
}

Sidecar sidecar_from_json(const nlohmann::json& j, const std::string& source, std::vector<std::string>* warnings) {
  if (!j.is_object()) throw InputError(source, 0, "", std::string("expected a JSON object, got ") + j.type_name());
  check_json_depth(j, source);  // `extra` copies values recursively
  Sidecar s;
  // The unit comes first: every length below is scaled by it.
  if (j.contains("unit")) {
    s.unit = Parser(source, 1.0).string(j["unit"], "unit");
    try {
      (void)inches_per_unit(s.unit);
    } catch (const ConfigError&) {
      throw InputError(source, 0, "unit", "unknown length unit '" + s.unit + "' (valid units: " + kValidUnits + ")");
    }
  }
  const Parser p(source, inches_per_unit(s.unit));
  for (const auto& [key, val] : j.items()) {
    if (key == "unit") continue;
    if (key == "feature") {
      s.feature = p.string(val, key);
    } else if (key == "feature_center") {
      s.feature_center = p.point(val, key, true);
    } else if (key == "feature_radius") {
      s.feature_radius = p.nonnegative_length(val, key);
    } else if (key == "swipe_direction") {
      // A direction, not a length: no unit scaling, normalized so callers can rely on |d| = 1.
      const Point2 d = p.point(val, key, false);
      const double n = norm(d);
      if (!(n > 0.0)) p.fail(key, "expected a non-zero direction vector");
      s.swipe_direction = {d.x / n, d.y / n};  // not (1/n) * d: 1/n overflows for denormal n
    } else if (key == "on_feature") {
      s.on_feature = p.region(val, key);
    } else if (key == "hand") {
      s.hand = p.hand(val, key);
    } else {
      const std::string_view meant = likely_key(key);
      if (warnings && !meant.empty())
        warnings->push_back(format_input_error(source, 0, key, "unknown key, kept as extra data; did you mean '" +
                                                                   std::string(meant) + "'?"));
      s.extra[key] = val;
    }
  }
  return s;
}

void check_json_depth(const nlohmann::json& j, const std::string& source) {
  std::vector<std::pair<const json*, int>> todo{{&j, 1}};
  while (!todo.empty()) {
    const auto [v, depth] = todo.back();
    todo.pop_back();
    if (!v->is_structured()) continue;
    if (depth > limits::kMaxJsonDepth)
      throw InputError(source, 0, "", "JSON nested deeper than " + std::to_string(limits::kMaxJsonDepth) + " levels");
    for (const auto& c : *v) todo.emplace_back(&c, depth + 1);
  }
}

nlohmann::json parse_json(const std::string& text, const std::string& source) {
  auto line_of = [&](std::size_t byte) {
    std::size_t line = 1;
    const std::size_t end = std::min<std::size_t>(byte > 0 ? byte - 1 : 0, text.size());
    for (std::size_t i = 0; i < end; ++i) line += text[i] == '\n';
    return line;
  };
  // The depth is bounded while parsing, so a 100,000-deep document is never built.
  const json::parser_callback_t bound = [&](int depth, json::parse_event_t event, json&) {
    if ((event == json::parse_event_t::object_start || event == json::parse_event_t::array_start) &&
        depth >= limits::kMaxJsonDepth)
      throw InputError(source, 0, "", "JSON nested deeper than " + std::to_string(limits::kMaxJsonDepth) + " levels");
    return true;
  };
  try {
    return json::parse(text, bound);
  } catch (const json::parse_error& e) {
    // Report the line of the offending byte; nlohmann counts bytes from 1.
    std::string what = e.what();
    const std::size_t pos = what.find("syntax error");
    throw InputError(source, line_of(e.byte), "", "malformed JSON: " + (pos == std::string::npos ? what : what.substr(pos)));
  } catch (const json::exception& e) {
    // Not a syntax error but still unreadable, e.g. a number that overflows a double (found by fuzz_sidecar).
    std::string what = e.what();
    const std::size_t pos = what.find("] ");
    throw InputError(source, 0, "", "malformed JSON: " + (pos == std::string::npos ? what : what.substr(pos + 2)));
  }
}

nlohmann::json sidecar_to_json(const Sidecar& s) {
  json j = json::object();
  for (const auto& [key, val] : s.extra.items())
    if (!is_known_key(key)) j[key] = val;
  j["unit"] = "inch";
  if (!s.feature.empty()) j["feature"] = s.feature;
  if (s.feature_center) j["feature_center"] = point_json(*s.feature_center);
  if (s.feature_radius) j["feature_radius"] = *s.feature_radius;
  j["swipe_direction"] = point_json(s.swipe_direction);
  if (!s.on_feature.empty()) {
    json discs = json::array(), boxes = json::array();
    for (const auto& d : s.on_feature.discs) discs.push_back({{"center", point_json(d.center)}, {"radius", d.radius}});
    for (const auto& b : s.on_feature.boxes)
      boxes.push_back({{"x_min", b.x_min}, {"y_min", b.y_min}, {"x_max", b.x_max}, {"y_max", b.y_max}});
    j["on_feature"] = {{"discs", discs}, {"boxes", boxes}};
  }
  if (s.hand) {
    json offsets = json::object();
    for (const auto& [name, off] : s.hand->sensor_offsets) offsets[name] = point_json(off);
    j["hand"] = {{"sensor_offsets", offsets}};
  }
  return j;
}

Sidecar read_sidecar(const std::string& path, std::vector<std::string>* warnings) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path, 0, "", "is a directory, expected a JSON sidecar file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "", "cannot open the sidecar file");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(path, 0, "", "cannot read the sidecar file");
  return sidecar_from_json(parse_json(ss.str(), path), path, warnings);
}

void write_sidecar(const std::string& path, const Sidecar& s) {
  AtomicFile f(path);
  f.stream() << sidecar_to_json(s).dump(2) << '\n';
  f.commit();
}

MaterialInfo material_info(const Sidecar& s) {
  MaterialInfo m;
  m.feature = s.feature;
  m.feature_center = s.feature_center;
  m.feature_radius = s.feature_radius;
  m.swipe_direction = s.swipe_direction;
  m.on_feature = s.on_feature;
  m.hand = s.hand;
  m.unit = s.unit;
  if (!s.extra.empty()) m.provenance = s.extra.dump();
  return m;
}

Sidecar sidecar_of(const MaterialInfo& m) {
  Sidecar s;
  s.feature = m.feature;
  s.feature_center = m.feature_center;
  s.feature_radius = m.feature_radius;
  s.swipe_direction = m.swipe_direction;
  s.on_feature = m.on_feature;
  s.hand = m.hand;
  s.unit = m.unit;
  if (!m.provenance.empty()) {
    s.extra = json::parse(m.provenance, nullptr, false);
    if (!s.extra.is_object()) throw ConfigError("MaterialInfo::provenance is not a JSON object: " + m.provenance);
  }
  return s;
}

}  // namespace hapticloc
