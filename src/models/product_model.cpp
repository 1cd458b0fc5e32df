#include "hapticloc/models/product_model.hpp"

#include <algorithm>

#include "hapticloc/core/error.hpp"

namespace hapticloc {

ProductModel::ProductModel(std::string name, std::vector<MeasurementModelPtr> parts)
    : name_(std::move(name)), parts_(std::move(parts)) {
  if (parts_.empty()) throw ConfigError("product model '" + name_ + "' has no parts");
  for (const auto& p : parts_)
    if (!p) throw ConfigError("product model '" + name_ + "' has a null part");
}

std::vector<std::size_t> ProductModel::channels() const {
  std::vector<std::size_t> out;
  for (const auto& p : parts_) {
    const auto c = p->channels();
    out.insert(out.end(), c.begin(), c.end());
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

void ProductModel::log_likelihood(const StateMatrix& states, const Measurement& z,
                                  Eigen::Ref<Eigen::VectorXd> out) const {
  if (out.size() != states.rows())
    throw ConfigError("model '" + name_ + "': output has " + std::to_string(out.size()) + " entries for " +
                      std::to_string(states.rows()) + " states");
  parts_.front()->log_likelihood(states, z, out);
  if (parts_.size() == 1) return;
  Eigen::VectorXd part(states.rows());
  for (std::size_t j = 1; j < parts_.size(); ++j) {
    parts_[j]->log_likelihood(states, z, part);
    out += part;  // Eq. 8: log of a product; parts are finite or -inf, so no NaN (no +inf)
  }
}

}  // namespace hapticloc
