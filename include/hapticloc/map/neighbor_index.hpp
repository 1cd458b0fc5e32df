#pragma once
// hapticloc's neighbour index over 2-D training states. Wraps a nanoflann kd-tree; nanoflann's types
// and its squared distances stay behind this boundary. Owns its points. Const queries are
// thread-safe.
#include <cstdint>
#include <memory>
#include <vector>

#include "hapticloc/core/types.hpp"

namespace hapticloc {

class NeighborIndex {
 public:
  explicit NeighborIndex(StateMatrix points);
  ~NeighborIndex();
  NeighborIndex(NeighborIndex&&) noexcept;
  NeighborIndex& operator=(NeighborIndex&&) noexcept;

  std::size_t size() const;
  const StateMatrix& points() const;

  /// The min(k, size()) nearest points to q, nearest first; `distances` are Euclidean (not squared).
  void knn(Point2 q, std::size_t k, std::vector<std::uint32_t>& indices, std::vector<double>& distances) const;

  /// All points within Euclidean distance `radius` of q (inclusive), unsorted.
  void radius(Point2 q, double radius, std::vector<std::uint32_t>& indices) const;

  /// Scratch of radius queries, reused across calls so a query allocates only while it grows.
  struct RadiusScratch {
    std::vector<std::pair<std::uint32_t, double>> matches;  // nanoflann's (index, squared distance)
  };
  /// The same into `indices`, using `scratch`.
  void radius(Point2 q, double radius, std::vector<std::uint32_t>& indices, RadiusScratch& scratch) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hapticloc
