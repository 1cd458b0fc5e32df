#include "hapticloc/map/neighbor_index.hpp"

#include <cmath>
#include <nanoflann.hpp>

namespace hapticloc {

namespace {
// Duck-typed dataset adaptor (nanoflann 1.4 API); the tree keeps a reference to it, so it lives in Impl.
struct StateCloud {
  const StateMatrix* pts;
  std::size_t kdtree_get_point_count() const { return static_cast<std::size_t>(pts->rows()); }
  double kdtree_get_pt(std::size_t i, std::size_t d) const { return (*pts)(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(d)); }
  template <class Bbox>
  bool kdtree_get_bbox(Bbox&) const { return false; }
};
using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, StateCloud>, StateCloud, 2,
                                                 std::uint32_t>;
}  // namespace

struct NeighborIndex::Impl {
  StateMatrix points;
  StateCloud cloud;
  Tree tree;
  explicit Impl(StateMatrix p)
      : points(std::move(p)), cloud{&points}, tree(2, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16)) {}
};

NeighborIndex::NeighborIndex(StateMatrix points) : impl_(std::make_unique<Impl>(std::move(points))) {}
NeighborIndex::~NeighborIndex() = default;
NeighborIndex::NeighborIndex(NeighborIndex&&) noexcept = default;
NeighborIndex& NeighborIndex::operator=(NeighborIndex&&) noexcept = default;

std::size_t NeighborIndex::size() const { return static_cast<std::size_t>(impl_->points.rows()); }
const StateMatrix& NeighborIndex::points() const { return impl_->points; }

void NeighborIndex::knn(Point2 q, std::size_t k, std::vector<std::uint32_t>& indices,
                        std::vector<double>& distances) const {
  const std::size_t n = std::min(k, size());
  indices.resize(n);
  distances.resize(n);
  if (n == 0) return;
  const double query[2] = {q.x, q.y};
  const std::size_t found = impl_->tree.knnSearch(query, n, indices.data(), distances.data());
  indices.resize(found);
  distances.resize(found);
  for (double& d : distances) d = std::sqrt(d);  // nanoflann's L2 is squared
}

void NeighborIndex::radius(Point2 q, double radius, std::vector<std::uint32_t>& indices) const {
  RadiusScratch scratch;
  this->radius(q, radius, indices, scratch);
}

void NeighborIndex::radius(Point2 q, double radius, std::vector<std::uint32_t>& indices, RadiusScratch& scratch) const {
  indices.clear();
  if (size() == 0 || !(radius >= 0.0)) return;
  const double query[2] = {q.x, q.y};
  auto& matches = scratch.matches;
  nanoflann::SearchParams params;
  params.sorted = false;
  // Inclusive bound on the squared distance: nanoflann's RadiusResultSet keeps d < r^2.
  const double r2 = std::nextafter(radius * radius, std::numeric_limits<double>::infinity());
  impl_->tree.radiusSearch(query, r2, matches, params);
  for (const auto& m : matches) indices.push_back(m.first);
}

}  // namespace hapticloc
