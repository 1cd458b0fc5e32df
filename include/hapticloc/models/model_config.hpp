#pragma once
// Parameters of the measurement models (docs/models.md). Defaults are the paper's: k = 30 (Eq. 4-7),
// Sigma_x = diag(0.0075) in^2 and Sigma_t = diag(0.001) (Eq. 9).
#include <cstddef>
#include <map>
#include <optional>
#include <string>

#include "hapticloc/core/region.hpp"

namespace hapticloc {

struct ModelConfig {
  std::size_t k = 30;                       ///< neighbours for the local Gaussians (Eq. 4-7)
  /// Covariance floor of the local Gaussians: (floor_fraction * corpus std of channel c)^2 is added
  /// to the diagonal of every local covariance, so a degenerate neighbourhood is never singular.
  /// Also floors Sigma_off of Eq. 12. A channel that is constant over the whole corpus gets variance 1.
  double floor_fraction = 0.05;
  std::string proprio_channels = "prop.*";  ///< selector (ChannelLayout::select)
  std::string tactile_channels = "tact.*";  ///< selector; grouped per sensor where a model needs it
  double gmm_sigma_x = 0.0075;              ///< Sigma_x = diag(gmm_sigma_x), inches^2 (Eq. 9)
  /// Sigma_t = diag(gmm_sigma_t), channel units^2 (Eq. 9). The default 0.001 is in the units of the
  /// paper's normalized tactile signals. <= 0 means "auto": 0.01 * the mean per-channel corpus
  /// variance of the channel group (a kernel std of 10 % of the typical channel spread), for
  /// channels in other units.
  double gmm_sigma_t = 0.001;
  /// Sigma_t's shape (Eq. 9): false (the paper's) = diag(gmm_sigma_t), the same for every channel;
  /// true = diag(gmm_sigma_t * v_c / mean v), v_c the corpus variance of channel c over the group's
  /// channels: for channels whose spreads differ (sensor counts of different gains), a kernel of
  /// the same relative width on each. `hapticloc fit` chooses it (docs/models.md). The on/off part
  /// (Eq. 10-12) keeps the shared value.
  bool gmm_sigma_t_per_channel = false;
  /// Eq. 9 visits only training states within r = gmm_cutoff_sigmas * sqrt(gmm_sigma_x) of the
  /// query (phi below exp(-c^2/2) of its peak: 3.4e-4 for c = 4). No state within r: the k nearest.
  double gmm_cutoff_sigmas = 4.0;
  /// Speed: the spacing of the StateLattice every part of a model is evaluated on (map length
  /// units). < 0 (default) = chosen from the data: sqrt(gmm_sigma_x) / 4 for a model with a
  /// mixture part (Eq. 9's kernel sets its smoothness), else r_k / 4 (r_k = median distance from a
  /// training state to its k-th neighbour), coarsened only if the lattice would exceed the node or memory
  /// limits (model_registry.hpp). > 0 = this spacing. 0 = exact at every state (the tests'
  /// reference). docs/models.md gives the approximation's bound and the measured agreement.
  double state_grid = -1.0;
  std::optional<Region> on_feature;         ///< overrides the map sidecar's region (Eq. 10-12)
  std::optional<HandGeometry> hand;         ///< overrides the map sidecar's hand (Eq. 11)

  /// Values for one sensor group of a model (the factors of Eq. 8: "prop" for the proprioceptive
  /// part, "tact.<sensor>" for one tactile sensor's part, "tact" for the on/off part over all
  /// sensors; model_groups() lists a model's). Unset: the model-wide value above.
  struct GroupValues {
    std::optional<std::size_t> k;
    std::optional<double> floor_fraction, gmm_sigma_x, gmm_sigma_t;
    std::optional<bool> gmm_sigma_t_per_channel;
  };
  /// Per group overrides, by group name (`hapticloc fit` fills them, apply_fitted). A group
  /// "tact.<sensor>" without an entry falls back to "tact", then to the model-wide values.
  std::map<std::string, GroupValues> groups;

  /// This config with the model-wide values replaced by `group`'s overrides (and groups cleared).
  ModelConfig for_group(const std::string& group) const {
    ModelConfig c = *this;
    c.groups.clear();
    auto apply = [&](const GroupValues& g) {
      if (g.k) c.k = *g.k;
      if (g.floor_fraction) c.floor_fraction = *g.floor_fraction;
      if (g.gmm_sigma_x) c.gmm_sigma_x = *g.gmm_sigma_x;
      if (g.gmm_sigma_t) c.gmm_sigma_t = *g.gmm_sigma_t;
      if (g.gmm_sigma_t_per_channel) c.gmm_sigma_t_per_channel = *g.gmm_sigma_t_per_channel;
    };
    if (group.rfind("tact.", 0) == 0)
      if (auto it = groups.find("tact"); it != groups.end()) apply(it->second);
    if (auto it = groups.find(group); it != groups.end()) apply(it->second);
    return c;
  }
};

}  // namespace hapticloc
