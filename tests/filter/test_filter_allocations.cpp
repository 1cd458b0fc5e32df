// No heap allocation inside a filter step after the first (issue: the per-call scratch was the
// bottleneck). Counted with a replaced global operator new, for every registered model on its
// default (lattice) path and on the exact path.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "hapticloc/filter/particle_filter.hpp"
#include "hapticloc/models/local_gaussian_model.hpp"
#include "hapticloc/models/model_registry.hpp"
#include "models/synthetic.hpp"

// The replacements pair malloc with free themselves; GCC cannot see that through the operators.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, std::align_val_t a) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  const std::size_t al = static_cast<std::size_t>(a);
  if (void* p = std::aligned_alloc(al, (n + al - 1) / al * al)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n, std::align_val_t a) { return operator new(n, a); }
// The nothrow forms too (std::stable_sort's buffer, for one): left to the sanitizer's allocator,
// their blocks would reach the free() below.
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void* operator new(std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  const std::size_t al = static_cast<std::size_t>(a);
  return std::aligned_alloc(al, (n + al - 1) / al * al);
}
void* operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t& t) noexcept { return operator new(n, a, t); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace hapticloc {
namespace {

// (model, state_grid, particles, k): k 0 = the default; k = 4 puts each 8-channel tactile sensor's
// local Gaussian in the low-rank form (d >= 2k).
class FilterAllocations : public ::testing::TestWithParam<std::tuple<std::string, double, std::size_t, std::size_t>> {};

TEST_P(FilterAllocations, NoneAfterTheFirstStep) {
  const auto& [name, grid, particles, k] = GetParam();
  const auto map = HapticMap::build(testing::synthetic_corpus(5));
  ModelConfig cfg;
  cfg.state_grid = grid;
  if (k > 0) cfg.k = k;
  const auto model = make_model(name, map, cfg);
  if (k > 0) {
    bool low_rank = false;
    for (const MeasurementModel* part : model->components())
      if (const auto* lg = dynamic_cast<const LocalGaussianModel*>(part)) low_rank = low_rank || lg->low_rank();
    ASSERT_TRUE(low_rank) << name << ", k " << k;
  }
  FilterConfig fc;
  fc.particles = particles;
  fc.seed = 3;
  ParticleFilter pf(model, map->bounds(), fc);
  Rng rng(9);
  // A swipe along x through the bump, with measurements from the synthetic generator.
  std::vector<Measurement> zs;
  for (int t = 0; t < 40; ++t) zs.push_back(testing::synthetic_measurement({0.3 + 0.035 * t, 1.0}, rng));
  const Point2 u{0.035, 0.0};
  for (int t = 0; t < 5; ++t) pf.step(u, zs[static_cast<std::size_t>(t)]);  // warm-up: buffers reach their size
  const long before = g_allocations.load();
  double trace = 0.0;
  for (int t = 5; t < 40; ++t) trace += pf.step(u, zs[static_cast<std::size_t>(t)]).trace();
  const long during = g_allocations.load() - before;
  EXPECT_EQ(during, 0) << name << " (state_grid " << grid << ", " << particles << " particles) allocated " << during
                       << " times in 35 steps";
  EXPECT_TRUE(std::isfinite(trace));
}

std::vector<std::tuple<std::string, double, std::size_t, std::size_t>> cases() {
  std::vector<std::tuple<std::string, double, std::size_t, std::size_t>> out;
  for (const auto& n : model_names()) {
    out.emplace_back(n, -1.0, 75, 0);   // the default lattice
    out.emplace_back(n, -1.0, 5000, 0);
  }
  for (const char* n : {"proprio+tactile", "tactile"})  // the low-rank form: lazy and all-pairs passes
    for (const std::size_t particles : {75, 5000}) out.emplace_back(n, -1.0, particles, 4);
  return out;
}

INSTANTIATE_TEST_SUITE_P(EveryModel, FilterAllocations, ::testing::ValuesIn(cases()),
                         [](const auto& info) {
                           std::string s = std::get<0>(info.param) + "_" + std::to_string(std::get<2>(info.param));
                           if (std::get<3>(info.param) > 0) s += "_k" + std::to_string(std::get<3>(info.param));
                           for (char& c : s)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return s;
                         });

}  // namespace
}  // namespace hapticloc
