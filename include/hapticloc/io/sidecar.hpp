#pragma once
// The JSON sidecar `FILE.json` beside a corpus or log CSV (docs/data-format.md). Optional for user
// data: every field has a default. Lengths in the file are in its `unit`; in memory they are inches.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "hapticloc/core/material_info.hpp"
#include "hapticloc/core/region.hpp"
#include "hapticloc/core/types.hpp"

namespace hapticloc {

/// Length units accepted in sidecars. Returns inches per unit; throws ConfigError listing the valid
/// ones ("inch", "in", "mm", "cm", "m").
double inches_per_unit(const std::string& unit);

struct Sidecar {
  std::string unit = "inch";                 ///< unit of lengths in the CSV and the sidecar file
  std::string feature;                       ///< feature name (informational), e.g. "bump"
  std::optional<Point2> feature_center;      ///< material frame, inches
  std::optional<double> feature_radius;      ///< inches; half the feature's outer extent
  Point2 swipe_direction{1.0, 0.0};          ///< unit vector of thumb travel in the material frame
  Region on_feature;                         ///< Section IV-A; empty if not given
  std::optional<HandGeometry> hand;          ///< sensor offsets from the thumb
  nlohmann::json extra = nlohmann::json::object();  ///< everything else (e.g. simulator parameters, seed)
};

/// Parses JSON `text` from `source` with the nesting depth bounded by limits::kMaxJsonDepth (deeper
/// documents would overflow the stack of any recursive consumer). InputError naming the source and
/// line on a syntax error, a number out of range or a too-deep document.
nlohmann::json parse_json(const std::string& text, const std::string& source);
/// InputError if `j` nests deeper than limits::kMaxJsonDepth. Iterative: safe on any depth.
void check_json_depth(const nlohmann::json& j, const std::string& source);

/// Reads `path`; throws InputError naming the file and the JSON field on any problem.
/// Lengths are converted to inches; a length beyond limits::kMaxCoordinate is an error. Unknown
/// top-level keys go to `extra`; one within a small edit distance of a known key (a typo such as
/// "units") adds a warning naming the likely key to `warnings`, if given.
Sidecar read_sidecar(const std::string& path, std::vector<std::string>* warnings = nullptr);
/// Same from parsed JSON (`source` names the origin for errors).
Sidecar sidecar_from_json(const nlohmann::json& j, const std::string& source,
                          std::vector<std::string>* warnings = nullptr);
/// Serializes in inches (unit "inch").
nlohmann::json sidecar_to_json(const Sidecar& s);
/// Writes atomically (temporary file + rename).
void write_sidecar(const std::string& path, const Sidecar& s);

/// The domain value a map holds: the known fields, `extra` kept verbatim as MaterialInfo::provenance.
MaterialInfo material_info(const Sidecar& s);
/// Back to a sidecar (for writing); throws ConfigError if `m.provenance` is not a JSON object.
Sidecar sidecar_of(const MaterialInfo& m);

}  // namespace hapticloc
