// Timing of log_likelihood on a paper-sized corpus (~23,000 pairs, 3 prop + 2 x 8 tactile channels).
// Disabled by default (CI stays fast); run with
//   test_models --gtest_also_run_disabled_tests --gtest_filter='*Timing*'
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>

#include "hapticloc/models/model_registry.hpp"
#include "synthetic.hpp"

namespace hapticloc {
namespace {

TEST(ModelTiming, DISABLED_PaperSizedCorpus) {
  const auto map = HapticMap::build(testing::synthetic_corpus(81, 6, 2.0 / 182.0, 0.1));
  std::printf("corpus: %zu pairs, %zu channels\n", map->size(), map->channels().size());
  Rng rng(82);
  const Measurement z = testing::synthetic_measurement(testing::true_state(), rng);
  std::uniform_real_distribution<double> u(0.0, 2.0);
  for (const auto& name : model_names()) {
    const auto model = make_model(name, map);
    for (Eigen::Index n : {Eigen::Index{75}, Eigen::Index{100000}}) {
      StateMatrix s(n, 2);
      for (Eigen::Index i = 0; i < n; ++i) s.row(i) << u(rng), u(rng);
      Eigen::VectorXd out(n);
      const int reps = n < 1000 ? 200 : 1;
      const auto t0 = std::chrono::steady_clock::now();
      for (int r = 0; r < reps; ++r) model->log_likelihood(s, z, out);
      const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / reps;
      std::printf("%-28s N=%6ld  %10.1f us/call  %8.3f us/particle  %9.0f calls/s\n", name.c_str(),
                  static_cast<long>(n), sec * 1e6, sec * 1e6 / static_cast<double>(n), 1.0 / sec);
    }
  }
}

}  // namespace
}  // namespace hapticloc
