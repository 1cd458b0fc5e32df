#pragma once
// How far a model's lattice path is from its exact path on one map and log: the approximation's
// error measured on the user's data, beside its speed (`hapticloc bench`, docs/performance.md).
// docs/models.md states the bound and the tests' corpus figures; on other sensors the error differs
// (a 64-channel corpus: an order larger, docs/models.md, Session 24). At evenly spaced log rows the
// two paths score the same states: half uniform over the map's box, half within 5 % of its extent of
// the row's ground truth (all uniform if the log has none). Only states within window_nats of the
// row's best exact value count: the ones that could carry posterior weight.
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "hapticloc/io/corpus.hpp"
#include "hapticloc/map/haptic_map.hpp"
#include "hapticloc/models/measurement_model.hpp"
#include "hapticloc/models/model_config.hpp"

namespace hapticloc {

struct LatticeAgreementConfig {
  std::size_t rows = 12;             ///< log rows sampled (at most the log's)
  std::size_t states_per_row = 400;  ///< >= 2
  double window_nats = 20.0;         ///< > 0
  std::uint64_t seed = 1;
};

struct LatticeAgreement {
  std::string model;
  std::size_t rows = 0;              ///< log rows scored
  std::size_t states = 0;            ///< states scored by both paths
  std::size_t weighted = 0;          ///< of them within window_nats of their row's best exact value
  std::size_t lattice_minus_inf = 0; ///< weighted states the lattice gave -inf (left out of the figures)
  double median = 0.0, p95 = 0.0, max = 0.0;  ///< |lattice - exact| over the other weighted states, nats
  double spacing = 0.0;              ///< the lattice's, map units
};

/// `fast` must have a lattice and `exact` none, over the same map and channels. Throws ConfigError on
/// an empty log, a model without (or, for `exact`, with) a lattice, or a bad config.
LatticeAgreement lattice_agreement(const MeasurementModel& fast, const MeasurementModel& exact, const HapticMap& map,
                                   const Corpus& log, const LatticeAgreementConfig& config = {});

/// The same for the registered model `name` (make_model) with `config`, against that config at
/// state_grid = 0. nullopt where `config` gives the model no lattice (state_grid 0, or a map too
/// small for one): its values are the exact path's already.
std::optional<LatticeAgreement> lattice_agreement(const std::string& name, const std::shared_ptr<const HapticMap>& map,
                                                  const ModelConfig& config, const Corpus& log,
                                                  const LatticeAgreementConfig& agreement = {});

/// Its fields as JSON (`hapticloc bench`'s "lattice_agreement" entries).
nlohmann::json to_json(const LatticeAgreement& a);

}  // namespace hapticloc
