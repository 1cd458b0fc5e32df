#include "hapticloc/core/parallel.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <vector>
#ifdef _OPENMP
#include <omp.h>
#endif

namespace hapticloc {
namespace {

TEST(ParallelFor, EveryIndexRunsExactlyOnceForAnyThreadCount) {
  for (const long n : {0L, 1L, 5L, 1000L})
    for (const int threads : {1, 2, 4}) {
      std::vector<std::atomic<int>> hits(static_cast<std::size_t>(n));
      parallel_for(n, threads, [&](long i) { hits[static_cast<std::size_t>(i)].fetch_add(1); });
      for (long i = 0; i < n; ++i) EXPECT_EQ(hits[static_cast<std::size_t>(i)].load(), 1) << "n " << n << " threads " << threads << " index " << i;
    }
}

TEST(ParallelFor, OneThreadRunsInOrderOnTheCallingThreadOutsideAnyParallelRegion) {
  std::vector<long> order;
  bool inside = false;
  parallel_for(100, 1, [&](long i) {
    order.push_back(i);
#ifdef _OPENMP
    inside = inside || omp_get_level() > 0;  // counts inactive (if(false)) regions too
#endif
  });
  ASSERT_EQ(order.size(), 100u);
  for (long i = 0; i < 100; ++i) EXPECT_EQ(order[static_cast<std::size_t>(i)], i);
  EXPECT_FALSE(inside) << "a one-thread loop entered an OpenMP region (libgomp allocates and enters the kernel)";
}

#ifdef _OPENMP
TEST(ParallelFor, SeveralThreadsRunInsideOneParallelRegion) {
  // omp_get_level, not omp_in_parallel: the runtime may give the region fewer threads
  // (OMP_THREAD_LIMIT, OMP_DYNAMIC), and it is still the one region.
  std::atomic<bool> all_inside{true};
  parallel_for(64, 2, [&](long) {
    if (omp_get_level() != 1) all_inside = false;
  });
  EXPECT_TRUE(all_inside.load());
}
#endif

}  // namespace
}  // namespace hapticloc
