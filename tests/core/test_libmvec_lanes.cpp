// vector_math.cpp runs exp, logf, sinf and cosf on libmvec's AVX-512 lanes where the CPU has them,
// and on its AVX2 lanes otherwise. That rests on the two giving the same values bit for bit (glibc
// 2.36), so a run from a seed does not depend on which of the two the CPU takes: checked here on the
// inputs the library feeds them, through the library's own entry points, against the AVX2 functions.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "hapticloc/core/vector_math.hpp"

#if HAPTICLOC_HAVE_LIBMVEC && defined(__x86_64__)
#include <immintrin.h>
extern "C" {
__m256 _ZGVdN8v_expf(__m256) __attribute__((target("avx2,fma")));
__m256d _ZGVdN4v_exp(__m256d) __attribute__((target("avx2,fma")));
__m256 _ZGVdN8v_logf(__m256) __attribute__((target("avx2,fma")));
__m256 _ZGVdN8v_sinf(__m256) __attribute__((target("avx2,fma")));
__m256 _ZGVdN8v_cosf(__m256) __attribute__((target("avx2,fma")));
__m256d _ZGVdN4v_log(__m256d) __attribute__((target("avx2,fma")));
}

namespace hapticloc {
namespace {

template <class T, class V, std::size_t L>
__attribute__((target("avx2,fma"))) std::vector<T> on_avx2(std::vector<T> x, V (*f)(V)) {
  x.resize((x.size() + L - 1) / L * L, T(0));  // the padding's results are not compared
  for (std::size_t i = 0; i < x.size(); i += L) {
    V v;
    std::memcpy(&v, x.data() + i, sizeof v);
    v = f(v);
    std::memcpy(x.data() + i, &v, sizeof v);
  }
  return x;
}

template <class T>
std::size_t differing(const std::vector<T>& a, const std::vector<T>& b, std::size_t n) {
  std::size_t count = 0;
  for (std::size_t i = 0; i < n; ++i) count += std::memcmp(&a[i], &b[i], sizeof(T)) != 0;
  return count;
}

TEST(LibmvecLanes, TheLibrarysLanesGiveTheAVX2FunctionsValuesBitForBit) {
  if (!__builtin_cpu_supports("avx2") || !__builtin_cpu_supports("fma")) GTEST_SKIP() << "no AVX2 here";
  // The mixture's psi: expf of [-56.25, 0] (floored, lattice_kernel_mixture.cpp); a margin into the
  // subnormal results. The weights: exp of [-745, 0] and beyond, -inf, 0.
  std::vector<float> ef;
  for (int i = 0; i <= 1 << 20; ++i) ef.push_back(-110.0f + 110.0f * static_cast<float>(i) / static_cast<float>(1 << 20));
  std::vector<double> ed;
  for (int i = 0; i <= 1 << 20; ++i) ed.push_back(-800.0 + 800.0 * static_cast<double>(i) / static_cast<double>(1 << 20));
  ed.insert(ed.end(), {-std::numeric_limits<double>::infinity(), 0.0, -0.0, -1e-300});
  // Box-Muller: u1 in [2^-32, 1] (log), angles in [0, 2 pi) (sin, cos).
  std::vector<float> lf, af;
  for (int i = 0; i <= 1 << 20; ++i) {
    lf.push_back(std::ldexp(1.0f + static_cast<float>(i % 4096) / 4096.0f, -32 + i / (1 << 15)));
    af.push_back(6.2831855f * static_cast<float>(i) / static_cast<float>(1 << 20));
  }
  std::vector<float> lib_ef = ef, lib_lf = lf, s(af.size()), c(af.size());
  std::vector<double> lib_ed = ed;
  exp_inplace(lib_ef.data(), lib_ef.size());
  exp_inplace(lib_ed.data(), lib_ed.size());
  log_inplace(lib_lf.data(), lib_lf.size());
  sin_cos(af.data(), s.data(), c.data(), af.size());
  EXPECT_EQ(differing(lib_ef, on_avx2<float, __m256, 8>(ef, _ZGVdN8v_expf), ef.size()), 0u) << vector_math_backend();
  EXPECT_EQ(differing(lib_ed, on_avx2<double, __m256d, 4>(ed, _ZGVdN4v_exp), ed.size()), 0u) << vector_math_backend();
  EXPECT_EQ(differing(lib_lf, on_avx2<float, __m256, 8>(lf, _ZGVdN8v_logf), lf.size()), 0u) << vector_math_backend();
  EXPECT_EQ(differing(s, on_avx2<float, __m256, 8>(af, _ZGVdN8v_sinf), af.size()), 0u) << vector_math_backend();
  EXPECT_EQ(differing(c, on_avx2<float, __m256, 8>(af, _ZGVdN8v_cosf), af.size()), 0u) << vector_math_backend();
  // log (double) is the one kept on AVX2 lanes: the AVX-512 one differs in the last bit of ~2e-4 of
  // inputs. The library's must still be the AVX2 values.
  std::vector<double> ld;
  for (int i = 0; i <= 1 << 16; ++i) ld.push_back(std::ldexp(1.0 + static_cast<double>(i % 512) / 512.0, -60 + i / 1024));
  std::vector<double> lib_ld = ld;
  log_inplace(lib_ld.data(), lib_ld.size());
  EXPECT_EQ(differing(lib_ld, on_avx2<double, __m256d, 4>(ld, _ZGVdN4v_log), ld.size()), 0u) << vector_math_backend();
}

TEST(LibmvecLanes, TheBackendNamesTheCPUsTier) {
  const std::string b = vector_math_backend();
  EXPECT_EQ(vector_math_uses_libmvec(), b != "Eigen");
  if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl") &&
      __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512cd"))
    EXPECT_EQ(b, "libmvec (AVX-512; log on AVX2)");
  else if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"))
    EXPECT_EQ(b, "libmvec (AVX2)");
  else
    EXPECT_EQ(b, "Eigen");
}

}  // namespace
}  // namespace hapticloc
#endif
