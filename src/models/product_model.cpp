#include "hapticloc/models/product_model.hpp"

#include <algorithm>

#include "hapticloc/core/error.hpp"

namespace hapticloc {

namespace {
struct Workspace final : ModelWorkspace {
  std::vector<std::unique_ptr<ModelWorkspace>> parts;
  std::vector<double> part;
  void set_threads(int t) override {
    ModelWorkspace::set_threads(t);
    for (auto& p : parts) p->set_threads(t);
  }
};
bool same(const StateLattice& a, const StateLattice& b) {
  return a.spacing == b.spacing && a.ix0 == b.ix0 && a.iy0 == b.iy0 && a.nx == b.nx && a.ny == b.ny;
}
}  // namespace

ProductModel::ProductModel(std::string name, std::vector<MeasurementModelPtr> parts)
    : name_(std::move(name)), parts_(std::move(parts)) {
  if (parts_.empty()) throw ConfigError("product model '" + name_ + "' has no parts");
  for (const auto& p : parts_)
    if (!p) throw ConfigError("product model '" + name_ + "' has a null part");
  for (const auto& p : parts_) channels_.insert(channels_.end(), p->channels().begin(), p->channels().end());
  std::sort(channels_.begin(), channels_.end());
  channels_.erase(std::unique(channels_.begin(), channels_.end()), channels_.end());
  const StateLattice* first = parts_.front()->lattice();
  bool shared = first != nullptr;
  for (const auto& p : parts_) shared = shared && p->lattice() && same(*p->lattice(), *first);
  if (shared) common_ = *first;
}

std::unique_ptr<ModelWorkspace> ProductModel::make_workspace() const {
  auto ws = std::make_unique<Workspace>();
  for (const auto& p : parts_) ws->parts.push_back(p->make_workspace());
  return ws;
}

void ProductModel::reserve(std::size_t n, ModelWorkspace& base) const {
  MeasurementModel::reserve(n, base);
  auto& ws = static_cast<Workspace&>(base);
  ws.part.reserve(std::max(n, common_ ? 4 * n : 0));  // the sparse path may list a node twice (cell listing)
  for (std::size_t j = 0; j < parts_.size(); ++j) {
    parts_[j]->reserve(n, *ws.parts[j]);
    ws.parts[j]->reserved = std::max(ws.parts[j]->reserved, n);
  }
}

void ProductModel::prepare(const Measurement& z, ModelWorkspace& base) const {
  auto& ws = static_cast<Workspace&>(base);
  for (std::size_t j = 0; j < parts_.size(); ++j) parts_[j]->prepare(z, *ws.parts[j]);
}

void ProductModel::exact_log_likelihood(const double* xy, std::size_t n, double* out, ModelWorkspace& base) const {
  auto& ws = static_cast<Workspace&>(base);
  ws.part.resize(n);
  parts_.front()->evaluate_prepared(xy, n, out, *ws.parts.front());
  for (std::size_t j = 1; j < parts_.size(); ++j) {
    parts_[j]->evaluate_prepared(xy, n, ws.part.data(), *ws.parts[j]);
    for (std::size_t r = 0; r < n; ++r) out[r] += ws.part[r];  // Eq. 8; parts are finite or -inf: no NaN
  }
}

void ProductModel::node_log_likelihood(std::span<const std::uint32_t> nodes, double* out, ModelWorkspace& base) const {
  auto& ws = static_cast<Workspace&>(base);
  ws.part.resize(nodes.size());
  parts_.front()->node_log_likelihood(nodes, out, *ws.parts.front());
  for (std::size_t j = 1; j < parts_.size(); ++j) {
    parts_[j]->node_log_likelihood(nodes, ws.part.data(), *ws.parts[j]);
    for (std::size_t r = 0; r < nodes.size(); ++r) out[r] += ws.part[r];
  }
}

bool ProductModel::has_cell_bound() const {
  return common_ && std::all_of(parts_.begin(), parts_.end(), [](const MeasurementModelPtr& p) { return p->has_cell_bound(); });
}

void ProductModel::cell_log_likelihood_bound(std::span<const std::uint32_t> cells, double* out,
                                             ModelWorkspace& base) const {
  auto& ws = static_cast<Workspace&>(base);
  ws.part.resize(cells.size());
  parts_.front()->cell_log_likelihood_bound(cells, out, *ws.parts.front());
  for (std::size_t j = 1; j < parts_.size(); ++j) {
    parts_[j]->cell_log_likelihood_bound(cells, ws.part.data(), *ws.parts[j]);
    for (std::size_t r = 0; r < cells.size(); ++r) out[r] += ws.part[r];  // +inf + -inf = NaN: the engine reads no bound
  }
}

double ProductModel::node_cost() const {
  double c = 0.0;
  for (const auto& p : parts_) c += p->node_cost();
  return c;
}

double ProductModel::node_bytes() const {
  if (!common_) return 0.0;
  double b = 0.0;
  for (const auto& p : parts_) b += p->node_bytes();
  return b;
}

}  // namespace hapticloc
