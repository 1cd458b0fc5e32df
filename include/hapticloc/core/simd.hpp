#pragma once
// HAPTICLOC_SIMD_CLONES: compile a hot loop for AVX2+FMA as well as the baseline x86-64 and pick at
// load time (GCC function multiversioning), so one portable binary uses the wider vectors where the
// CPU has them. Results may differ from the baseline clone in the last bits (FMA contraction); the
// tests' tolerances are far above that.
//
// HAPTICLOC_SIMD_CLONES_NO_FMA: AVX2 lanes without FMA. GCC contracts a * b + c into one rounding
// wherever FMA is enabled (C++ has no ISO-mode exception), so a clone without it rounds every
// product and sum as the baseline does: the same values bit for bit on any CPU.
//
// HAPTICLOC_SIMD_CLONES_WIDE: HAPTICLOC_SIMD_CLONES plus an AVX-512 (x86-64-v4) clone, for loops whose
// values do not depend on the vector width: elementwise work and exact reductions (min, max, integer
// sums), never a floating-point sum, whose order the width would change. The filter's per-particle
// loops (normal draws, resampling pointers, locating states): ~9 % of the filter's own 100,000-particle
// step (no model).
//
// HAPTICLOC_ALIGN_LOOPS: start the function's loops on 64-byte boundaries (GCC). Eq. 9's cell-sum loop
// (LatticeKernelMixture::compute_block) ran ~1.3x slower on this machine's AMD EPYC when a link happened to
// place it 48 bytes into a 64-byte line: the same instructions, fast or slow by where they landed.
#if defined(__GNUC__) && !defined(__clang__)
#define HAPTICLOC_ALIGN_LOOPS __attribute__((optimize("align-loops=64")))
#else
#define HAPTICLOC_ALIGN_LOOPS
#endif
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(HAPTICLOC_NO_SIMD_CLONES)
#define HAPTICLOC_SIMD_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#define HAPTICLOC_SIMD_CLONES_NO_FMA __attribute__((target_clones("avx2", "default")))
#define HAPTICLOC_SIMD_CLONES_WIDE __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#define HAPTICLOC_HAS_SIMD_CLONES 1  // a function may also be written once per target (gnu::target)
#else
#define HAPTICLOC_HAS_SIMD_CLONES 0
#define HAPTICLOC_SIMD_CLONES
#define HAPTICLOC_SIMD_CLONES_NO_FMA
#define HAPTICLOC_SIMD_CLONES_WIDE
#endif
