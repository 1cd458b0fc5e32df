#pragma once
// Elementwise exp, log, sin and cos over arrays, the transcendental part of the hot loops (Eq. 9's
// psi, the filter's weights, Box-Muller draws). Where the CPU has AVX2+FMA (x86-64-v3) and glibc's
// vector math library (libmvec) was found at build time, they run on its 8-lane (float) or 4-lane
// (double) functions, on AVX-512 (x86-64-v4) on its 16- and 8-lane ones (the same values except log,
// which stays on AVX2 there), chosen at load time; elsewhere on Eigen's packet math. Both are within a few
// ulp of the correctly rounded value wherever it is a normal number, so results may differ between
// the two in the last bits. Below that they part: for exp of x < -709 (-inf included) Eigen 3.4
// returns ~5.6e-309 where libmvec returns the subnormal or 0 (the callers here use such values only
// as negligible weights), and Eigen's log of a subnormal is wrong (no caller here passes one: the
// normal draws' u1 >= 2^-32). Every element gets the same lane code wherever it sits in the array (tails
// are padded), so a value does not depend on the array's length or alignment.
#include <cstddef>

namespace hapticloc {

/// v[i] <- exp(v[i]) for i < n.
void exp_inplace(float* v, std::size_t n);
void exp_inplace(double* v, std::size_t n);
/// v[i] <- log(v[i]) for i < n.
void log_inplace(float* v, std::size_t n);
void log_inplace(double* v, std::size_t n);
/// s[i] = sin(a[i]), c[i] = cos(a[i]) for i < n.
void sin_cos(const float* a, float* s, float* c, std::size_t n);

/// True if this process uses the libmvec (AVX2 or AVX-512) versions.
bool vector_math_uses_libmvec();
/// What this process's elementwise functions run on: "libmvec (AVX-512; log on AVX2)", "libmvec (AVX2)"
/// or "Eigen".
const char* vector_math_backend();

}  // namespace hapticloc
