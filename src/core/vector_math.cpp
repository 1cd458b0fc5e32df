#include "hapticloc/core/vector_math.hpp"

#include <Eigen/Core>
#include <algorithm>

#if HAPTICLOC_HAVE_LIBMVEC
#include <immintrin.h>
// glibc's vector ABI names (libmvec): 'd' = AVX2, N8/N4 = lanes, v = one vector argument.
extern "C" {
__m256 _ZGVdN8v_expf(__m256) __attribute__((target("avx2,fma")));
__m256d _ZGVdN4v_exp(__m256d) __attribute__((target("avx2,fma")));
__m256d _ZGVdN4v_log(__m256d) __attribute__((target("avx2,fma")));
__m256 _ZGVdN8v_logf(__m256) __attribute__((target("avx2,fma")));
__m256 _ZGVdN8v_sinf(__m256) __attribute__((target("avx2,fma")));
__m256 _ZGVdN8v_cosf(__m256) __attribute__((target("avx2,fma")));
// 'e' = AVX-512: 16 (float) or 8 (double) lanes.
__m512 _ZGVeN16v_expf(__m512) __attribute__((target("avx512f")));
__m512d _ZGVeN8v_exp(__m512d) __attribute__((target("avx512f")));
__m512 _ZGVeN16v_logf(__m512) __attribute__((target("avx512f")));
__m512 _ZGVeN16v_sinf(__m512) __attribute__((target("avx512f")));
__m512 _ZGVeN16v_cosf(__m512) __attribute__((target("avx512f")));
}
#define HAPTICLOC_BASELINE __attribute__((target("default")))
#define HAPTICLOC_V3 __attribute__((target("arch=x86-64-v3")))
#define HAPTICLOC_V4 __attribute__((target("arch=x86-64-v4")))
#else
#define HAPTICLOC_BASELINE
#endif

namespace hapticloc {

namespace {

// Baseline: Eigen's packet math (SSE2 on x86-64), kChunk elements at a time through an aligned
// fixed-size buffer, the tail padded: Eigen's own loop over an array takes its unaligned head and tail
// through std::exp, so a value would depend on where it sits.
template <class T, class F>
void eigen_chunks(const T* in, T* out, std::size_t n, T pad, F f) {
  constexpr int kChunk = 8;
  alignas(32) Eigen::Array<T, kChunk, 1> buf;
  for (std::size_t i = 0; i < n; i += kChunk) {
    const std::size_t len = std::min<std::size_t>(kChunk, n - i);
    buf.setConstant(pad);
    std::copy(in + i, in + i + len, buf.data());
    buf = f(buf);
    std::copy(buf.data(), buf.data() + len, out + i);
  }
}

HAPTICLOC_BASELINE void expf_lanes(float* v, std::size_t n) {
  eigen_chunks(v, v, n, 0.0f, [](const auto& x) { return x.exp().eval(); });
}
HAPTICLOC_BASELINE void exp_lanes(double* v, std::size_t n) {
  eigen_chunks(v, v, n, 0.0, [](const auto& x) { return x.exp().eval(); });
}
HAPTICLOC_BASELINE void log_lanes(double* v, std::size_t n) {
  eigen_chunks(v, v, n, 1.0, [](const auto& x) { return x.log().eval(); });
}
HAPTICLOC_BASELINE void logf_lanes(float* v, std::size_t n) {
  eigen_chunks(v, v, n, 1.0f, [](const auto& x) { return x.log().eval(); });
}
HAPTICLOC_BASELINE void sincos_lanes(const float* a, float* s, float* c, std::size_t n) {
  eigen_chunks(a, s, n, 0.0f, [](const auto& x) { return x.sin().eval(); });
  eigen_chunks(a, c, n, 0.0f, [](const auto& x) { return x.cos().eval(); });
}
HAPTICLOC_BASELINE bool libmvec_lanes() { return false; }
HAPTICLOC_BASELINE const char* backend() { return "Eigen"; }

#if HAPTICLOC_HAVE_LIBMVEC
// Full vectors in place, then the tail through a padded vector (the padding's results, log(0) = -inf
// among them, are discarded).
template <class V, std::size_t L, class T, class F>
HAPTICLOC_V3 inline void lanes(T* v, std::size_t n, F f, V (*load)(const T*), void (*store)(T*, V)) {
  std::size_t i = 0;
  for (; i + L <= n; i += L) store(v + i, f(load(v + i)));
  if (i == n) return;
  alignas(32) T tail[L] = {};
  std::copy(v + i, v + n, tail);
  store(tail, f(load(tail)));
  std::copy(tail, tail + (n - i), v + i);
}

HAPTICLOC_V3 __m256 load8(const float* p) { return _mm256_loadu_ps(p); }
HAPTICLOC_V3 void store8(float* p, __m256 x) { _mm256_storeu_ps(p, x); }
HAPTICLOC_V3 __m256d load4(const double* p) { return _mm256_loadu_pd(p); }
HAPTICLOC_V3 void store4(double* p, __m256d x) { _mm256_storeu_pd(p, x); }

HAPTICLOC_V3 void expf_lanes(float* v, std::size_t n) { lanes<__m256, 8>(v, n, _ZGVdN8v_expf, load8, store8); }
HAPTICLOC_V3 void exp_lanes(double* v, std::size_t n) { lanes<__m256d, 4>(v, n, _ZGVdN4v_exp, load4, store4); }
HAPTICLOC_V3 void log_lanes(double* v, std::size_t n) { lanes<__m256d, 4>(v, n, _ZGVdN4v_log, load4, store4); }
HAPTICLOC_V3 void logf_lanes(float* v, std::size_t n) { lanes<__m256, 8>(v, n, _ZGVdN8v_logf, load8, store8); }
HAPTICLOC_V3 void sincos_lanes(const float* a, float* s, float* c, std::size_t n) {
  std::copy(a, a + n, s);
  std::copy(a, a + n, c);
  lanes<__m256, 8>(s, n, _ZGVdN8v_sinf, load8, store8);
  lanes<__m256, 8>(c, n, _ZGVdN8v_cosf, load8, store8);
}
HAPTICLOC_V3 bool libmvec_lanes() { return true; }
HAPTICLOC_V3 const char* backend() { return "libmvec (AVX2)"; }

// AVX-512 (x86-64-v4): libmvec's 16- and 8-lane functions. On glibc 2.36 expf, exp, logf, sinf and cosf
// give the AVX2 functions' values bit for bit over the ranges used here (tests/core/test_libmvec_lanes.cpp
// checks it on the machine that runs it), so a run does not depend on which of the two the CPU takes. log
// does not (the last bit of ~2e-4 of inputs): it stays on AVX2 lanes.
template <class V, std::size_t L, class T, class F>
HAPTICLOC_V4 inline void lanes512(T* v, std::size_t n, F f, V (*load)(const T*), void (*store)(T*, V)) {
  std::size_t i = 0;
  for (; i + L <= n; i += L) store(v + i, f(load(v + i)));
  if (i == n) return;
  alignas(64) T tail[L] = {};
  std::copy(v + i, v + n, tail);
  store(tail, f(load(tail)));
  std::copy(tail, tail + (n - i), v + i);
}

HAPTICLOC_V4 __m512 load16(const float* p) { return _mm512_loadu_ps(p); }
HAPTICLOC_V4 void store16(float* p, __m512 x) { _mm512_storeu_ps(p, x); }
HAPTICLOC_V4 __m512d load8d(const double* p) { return _mm512_loadu_pd(p); }
HAPTICLOC_V4 void store8d(double* p, __m512d x) { _mm512_storeu_pd(p, x); }

HAPTICLOC_V4 void expf_lanes(float* v, std::size_t n) { lanes512<__m512, 16>(v, n, _ZGVeN16v_expf, load16, store16); }
HAPTICLOC_V4 void exp_lanes(double* v, std::size_t n) { lanes512<__m512d, 8>(v, n, _ZGVeN8v_exp, load8d, store8d); }
HAPTICLOC_V4 void logf_lanes(float* v, std::size_t n) { lanes512<__m512, 16>(v, n, _ZGVeN16v_logf, load16, store16); }
HAPTICLOC_V4 void sincos_lanes(const float* a, float* s, float* c, std::size_t n) {
  std::copy(a, a + n, s);
  std::copy(a, a + n, c);
  lanes512<__m512, 16>(s, n, _ZGVeN16v_sinf, load16, store16);
  lanes512<__m512, 16>(c, n, _ZGVeN16v_cosf, load16, store16);
}
HAPTICLOC_V4 const char* backend() { return "libmvec (AVX-512; log on AVX2)"; }
#endif

}  // namespace

void exp_inplace(float* v, std::size_t n) { expf_lanes(v, n); }
void exp_inplace(double* v, std::size_t n) { exp_lanes(v, n); }
void log_inplace(float* v, std::size_t n) { logf_lanes(v, n); }
void log_inplace(double* v, std::size_t n) { log_lanes(v, n); }
void sin_cos(const float* a, float* s, float* c, std::size_t n) { sincos_lanes(a, s, c, n); }
bool vector_math_uses_libmvec() { return libmvec_lanes(); }
const char* vector_math_backend() { return backend(); }

}  // namespace hapticloc
