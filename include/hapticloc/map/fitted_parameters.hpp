#pragma once
// Parameters fitted to a training corpus by `hapticloc fit` (docs/models.md, "Fitting"), stored in
// the map (format version 2; version 3 adds per sensor group values) so every command that reads
// the map uses them by default. Values are
// in the map's internal units (lengths in inches, areas in in^2, channels as recorded).
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace hapticloc {

/// One chosen value, with how it was chosen and its evidence.
struct FittedParameter {
  std::string model;          ///< registry name ("tactile-gmm"); parameters of one model only
  std::string name;           ///< "k", "floor_fraction", "gmm_sigma_x", "gmm_sigma_t", "process_var", "inject_fraction"
  double value = 0;           ///< chosen value
  double default_value = 0;   ///< the paper's default (always in the search set)
  std::string criterion;      ///< "held-out log-likelihood" or "held-out final error"
  double score = 0;           ///< held-out score of `value` (log-likelihood per row, nats; or error, inches)
  double default_score = 0;   ///< the same for the default
  std::size_t candidates = 0; ///< size of the search set
  /// The sensor group it applies to (ModelConfig::groups: "prop", "tact.<sensor>", "tact"); ""
  /// = every group of the model (a one-group model, or a filter parameter). Absent in v2 maps.
  std::string group;
};

struct FittedParameters {
  std::string folds;          ///< how the data was split: "4 folds by scan", "5 folds by swipe"
  std::string corpus;         ///< the corpus fitted on
  std::vector<FittedParameter> values;

  /// The value fitted for (model, name, group), or nullptr.
  const FittedParameter* find(const std::string& model, const std::string& name, const std::string& group = "") const;
};

nlohmann::json fitted_to_json(const FittedParameters& f);
/// Throws std::runtime_error (nlohmann's or ours) describing a malformed record; the map loader
/// reports it as a corrupt map.
FittedParameters fitted_from_json(const nlohmann::json& j);

}  // namespace hapticloc
