#pragma once
// Conditional independence given state (Eq. 8, and Eq. 11 across sensors): the log-likelihood of
// a product model is the sum of its parts' log-likelihoods. If every part shares one lattice, the
// product is evaluated on it as one field (one interpolation per state, whatever the part count).
// Immutable; const calls are thread-safe.
#include <string>
#include <vector>

#include "hapticloc/models/measurement_model.hpp"

namespace hapticloc {

class ProductModel final : public MeasurementModel {
 public:
  /// At least one part, none null; throws ConfigError otherwise.
  ProductModel(std::string name, std::vector<MeasurementModelPtr> parts);

  std::string name() const override { return name_; }
  /// Union of the parts' channels, sorted.
  const std::vector<std::size_t>& channels() const override { return channels_; }
  std::unique_ptr<ModelWorkspace> make_workspace() const override;
  const StateLattice* lattice() const override { return common_ ? &*common_ : nullptr; }
  void prepare(const Measurement& z, ModelWorkspace& ws) const override;
  void reserve(std::size_t n, ModelWorkspace& ws) const override;
  void exact_log_likelihood(const double* xy, std::size_t n, double* out, ModelWorkspace& ws) const override;
  void node_log_likelihood(std::span<const std::uint32_t> nodes, double* out, ModelWorkspace& ws) const override;
  /// Every part has bounds (a bound of Eq. 8's sum: the parts' bounds added).
  bool has_cell_bound() const override;
  void cell_log_likelihood_bound(std::span<const std::uint32_t> cells, double* out, ModelWorkspace& ws) const override;
  /// The parts' records at a node of the shared lattice (0 without one: the parts count their own).
  double node_bytes() const override;
  double node_cost() const override;  ///< the parts' sum

  const std::vector<MeasurementModelPtr>& parts() const { return parts_; }
  std::vector<const MeasurementModel*> components() const override {
    std::vector<const MeasurementModel*> out;
    for (const auto& p : parts_) out.push_back(p.get());
    return out;
  }

 private:
  std::string name_;
  std::vector<MeasurementModelPtr> parts_;
  std::vector<std::size_t> channels_;
  std::optional<StateLattice> common_;
};

}  // namespace hapticloc
