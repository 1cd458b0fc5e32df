#pragma once
// Measurement models selected by name (config files and the CLI). One table maps each name to its
// recipe of parts, combined by a product (Eq. 8), so new channel sets need no new code. The table
// also chooses the one StateLattice all parts of a model share (ModelConfig::state_grid).
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hapticloc/core/state_lattice.hpp"
#include "hapticloc/map/haptic_map.hpp"
#include "hapticloc/models/measurement_model.hpp"
#include "hapticloc/models/model_config.hpp"

namespace hapticloc {

/// The kinds of parts a model is made of.
enum class PartKind {
  kProprioGaussian,   ///< Eq. 4-5 over the proprioceptive channels
  kTactileGaussians,  ///< Eq. 6-7, one per tactile sensor
  kTactileMixtures,   ///< Eq. 9, one per tactile sensor
  kOnOffMixture,      ///< Eq. 10-12 over all tactile sensors
};

struct ModelRecipe {
  std::string name;
  std::vector<PartKind> parts;
  std::string summary;  ///< one line for help texts
};

/// One sensor group of a model: the channels one factor of Eq. 8 reads, and the part built over them.
/// Its name keys ModelConfig::groups: "prop", "tact.<sensor>" (one part per tactile sensor) or
/// "tact" (the on/off part over all tactile sensors).
struct ModelGroup {
  std::string name;
  PartKind kind;
  std::vector<std::size_t> channels;
};

/// The registry's table, in the paper's order.
const std::vector<ModelRecipe>& model_recipes();

/// Names accepted by make_model, in the paper's order (the table's names).
std::vector<std::string> model_names();

/// Limits of the lattice a model is evaluated on: beyond them the spacing is coarsened.
inline constexpr double kMaxLatticeNodes = 2097152.0;      ///< 2^21 nodes
inline constexpr double kMaxLatticeBytes = 768.0 * 1048576.0;  ///< model tables + one workspace

/// The lattice `recipe` would use over `map` with `config` (nullopt: exact).
std::optional<StateLattice> choose_lattice(const ModelRecipe& recipe, const HapticMap& map, const ModelConfig& config);

/// The same from the parts' shape: whether the model has local-Gaussian and mixture parts, and the
/// bytes it stores per lattice node (tables and one workspace).
std::optional<StateLattice> choose_lattice(const HapticMap& map, const ModelConfig& config, bool gaussian, bool mixture,
                                           double bytes_per_node);

/// Median distance from a training state to its k-th nearest neighbour (a deterministic sample of
/// up to 512 states): the local Gaussians' neighbourhood radius, in map length units.
double neighbourhood_radius(const HapticMap& map, std::size_t k);

/// The sensor groups of `recipe` over `layout`, in the order of make_model's parts (a product's
/// parts(): one per group). Throws as make_model for channels the model needs but the layout lacks.
std::vector<ModelGroup> model_groups(const ModelRecipe& recipe, const ChannelLayout& layout, const ModelConfig& config);

/// Builds a model over `map`; each part uses its group's values (ModelConfig::for_group). Throws ConfigError for an unknown name (listing the valid ones), for
/// channels the model needs but the map lacks (naming them), or for a missing on-feature region or
/// hand description where "onoff" needs one.
MeasurementModelPtr make_model(const std::string& name, std::shared_ptr<const HapticMap> map,
                               const ModelConfig& config = {});

}  // namespace hapticloc
