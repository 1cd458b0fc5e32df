#pragma once
// `hapticloc fit`: chooses each model's parameters from held-out training data (docs/models.md,
// "Fitting"). The corpus is split into folds by scan (or by swipe when it has fewer than 3 scans;
// never by row: neighbouring rows are not independent). For each fold a map is built from the other
// folds and the held-out rows are scored:
//   * k and the covariance floor (Eq. 4-7), Sigma_x and Sigma_t (Eq. 9), per sensor group (the
//     factors of Eq. 8, model_groups()): mean held-out log p_g(z_i | x_i) of the group's own part
//     at the true state (exact path), coordinate-wise over candidate sets;
//   * Q (Eq. 3) and the re-draw fraction: mean L2 error of the filter over the second half of each
//     held-out swipe (from the prior, as evaluate runs it).
// The paper's defaults are always candidates, so a fitted value never scores worse on held-out data
// than the default. Candidates are scaled by the data (neighbourhood radius, step length, channel
// variance), so nothing depends on the corpus's unit.
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "hapticloc/filter/localizer.hpp"
#include "hapticloc/io/corpus.hpp"
#include "hapticloc/map/fitted_parameters.hpp"
#include "hapticloc/map/haptic_map.hpp"
#include "hapticloc/models/model_config.hpp"

namespace hapticloc {

struct FitConfig {
  std::vector<std::string> models{"tactile", "tactile-gmm"};
  std::size_t folds = 4;              ///< at most; by scan when the corpus has >= 3 scans, else by swipe
  std::size_t max_rows_per_fold = 400;  ///< held-out rows scored per fold and candidate (an even stride)
  /// Filter steps per fold and candidate: whole swipes are added until this is reached (the budget).
  std::size_t max_steps_per_fold = 400;
  std::size_t max_swipes_per_fold = 16; ///< held-out swipes filtered per fold and candidate (Q, re-draw)
  bool fit_filter = true;             ///< also Q and the re-draw fraction
  ModelConfig model;                  ///< channel selectors, cutoff; the paper's values are the defaults
  FilterConfig filter;                ///< particles and seed of the held-out filter runs; Q/re-draw defaults
  std::size_t threads = 0;            ///< 0: all hardware threads
  /// (what, done, total) now and then; may be empty.
  std::function<void(const std::string&, std::size_t, std::size_t)> progress;
};

/// One point of a validation curve: a candidate's held-out score.
struct ValidationPoint {
  std::string model, parameter, criterion;
  double value = 0, score = 0;
  bool is_default = false, chosen = false;
  std::string group;  ///< the sensor group (FittedParameter::group); "" = the whole model
};

struct FitResult {
  FittedParameters fitted;
  std::vector<ValidationPoint> curves;
};

FitResult fit_parameters(const Corpus& corpus, const FitConfig& config);

/// Eq. 9 (with eta) summed over sensor groups at state x for every sigma_t in `sigma_ts` at once:
/// the pairs within cutoff_sigmas * sqrt(sigma_x) (else the fallback_k nearest), as the
/// LazyMixtureModel's exact path. The fitter's joint (Sigma_x, Sigma_t) search uses it: the pairs and
/// their distances do not depend on sigma_t. Tested equal to the model.
std::vector<double> mixture_log_likelihoods(const HapticMap& map, const std::vector<std::vector<std::size_t>>& groups,
                                            Point2 x, const Eigen::Ref<const Eigen::VectorXd>& z, double sigma_x,
                                            const std::vector<double>& sigma_ts, double cutoff_sigmas,
                                            std::size_t fallback_k);

/// The same per sensor group, each with its own Sigma_t set: out[g][t] is Eq. 9 (with eta) of group
/// g alone at sigma_ts[g][t]; with `weights` (one per channel of each group), at Sigma_t =
/// diag(sigma_ts[g][t] * weights[g][c]) (ModelConfig::gmm_sigma_t_per_channel). The fitter's
/// per-group search uses it.
std::vector<std::vector<double>> mixture_group_log_likelihoods(const HapticMap& map,
                                                               const std::vector<std::vector<std::size_t>>& groups,
                                                               Point2 x, const Eigen::Ref<const Eigen::VectorXd>& z,
                                                               double sigma_x,
                                                               const std::vector<std::vector<double>>& sigma_ts,
                                                               double cutoff_sigmas, std::size_t fallback_k,
                                                               const std::vector<std::vector<double>>& weights = {});

/// CSV of the validation curves: model,parameter,criterion,value,score,default,chosen,group.
std::string validation_curves_csv(const FitResult& r);

/// Overlays the values fitted for `model` in `fitted` on `mc` and `fc` (a group's value into
/// mc.groups), except those named in `overridden` (options the user gave, which override every group): "k", "floor_fraction", "gmm_sigma_x", "gmm_sigma_t", "gmm_sigma_t_per_channel",
/// "process_var", "inject_fraction". Returns the names applied.
std::vector<std::string> apply_fitted(const FittedParameters& fitted, const std::string& model, ModelConfig& mc,
                                      FilterConfig& fc, const std::vector<std::string>& overridden = {});

}  // namespace hapticloc
