#pragma once
// A measurement model raised to a power beta in (0, 1]: log p(z | x) * beta. The models of Eq. 4-12
// treat successive samples as independent given the state, but on the robot (and the simulator)
// samples 8.5 ms apart share per-swipe errors (the squeeze of the torque controller, a fingertip
// that stays on or slides off an edge, stick-slip lag): their residuals are correlated over many
// samples, so the product of likelihoods counts the same evidence several times and the particle
// covariance the stopping rule trusts is too small. Tempering with beta ~ 1 / (samples per
// independent error) is the standard correction for that overcounting (a "power likelihood").
// Wraps any model through the public interface; thread-safe like the wrapped model.
#include "hapticloc/models/measurement_model.hpp"

namespace hapticloc {

class TemperedModel final : public MeasurementModel {
 public:
  /// ConfigError unless 0 < beta <= 1 and `inner` is set.
  TemperedModel(MeasurementModelPtr inner, double beta);

  std::string name() const override;
  const std::vector<std::size_t>& channels() const override { return inner_->channels(); }
  std::unique_ptr<ModelWorkspace> make_workspace() const override { return inner_->make_workspace(); }
  std::vector<const MeasurementModel*> components() const override { return inner_->components(); }
  const StateLattice* lattice() const override { return inner_->lattice(); }
  void prepare(const Measurement& z, ModelWorkspace& ws) const override { inner_->prepare(z, ws); }
  void exact_log_likelihood(const double* xy, std::size_t n, double* out, ModelWorkspace& ws) const override;
  void reserve(std::size_t n, ModelWorkspace& ws) const override { inner_->reserve(n, ws); }
  void node_log_likelihood(std::span<const std::uint32_t> nodes, double* out, ModelWorkspace& ws) const override;
  double beta() const { return beta_; }

 private:
  MeasurementModelPtr inner_;
  double beta_;
};

}  // namespace hapticloc
