#pragma once
// The paper's findings (issue 3, "what must be shown"), each computed from an ExperimentResult with
// the numbers that decide it. Thresholds are stated in each Finding's criterion; tests/findings
// checks the same criteria. Means are over seeds (ModelAggregate::figures).
#include <string>
#include <vector>

#include "hapticloc/eval/experiment.hpp"
#include "hapticloc/eval/tactile_svd.hpp"

namespace hapticloc {

struct Finding {
  std::string id;         ///< "1".."6"
  std::string feature;    ///< "" for findings over all features
  std::string claim;      ///< the paper's statement
  std::string criterion;  ///< what is computed and compared
  std::string numbers;    ///< the measured values
  bool holds = false;
  bool computable = true; ///< false if a model or figure was missing
};

/// SVD thresholds of finding 5: "a few dominant singular values and a long tail".
struct SvdFindingThresholds {
  /// sigma_4 / sigma_last above this: more than three dimensions carry signal above the tail (scale-
  /// free; the paper's middle fingertip: 0.7418 / 0.0664 = 11).
  double fourth_over_last_min = 3.0;
  double last_max = 0.1;     ///< sigma_last / sigma_1 below this: the tail is small
  /// Finding 6: the paper's four dominant dimensions in its form of Gamma (standardized), every seed.
  FourDominantShape four_dominant;
};

std::vector<Finding> paper_findings(const ExperimentResult& result, SvdFindingThresholds svd = {});

}  // namespace hapticloc
