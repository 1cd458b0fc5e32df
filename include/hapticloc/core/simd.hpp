#pragma once
// HAPTICLOC_SIMD_CLONES: compile a hot loop for AVX2+FMA as well as the baseline x86-64 and pick at
// load time (GCC function multiversioning), so one portable binary uses the wider vectors where the
// CPU has them. Results may differ from the baseline clone in the last bits (FMA contraction); the
// tests' tolerances are far above that.
//
// HAPTICLOC_SIMD_CLONES_NO_FMA: AVX2 lanes without FMA. GCC contracts a * b + c into one rounding
// wherever FMA is enabled (C++ has no ISO-mode exception), so a clone without it rounds every
// product and sum as the baseline does: the same values bit for bit on any CPU.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(HAPTICLOC_NO_SIMD_CLONES)
#define HAPTICLOC_SIMD_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#define HAPTICLOC_SIMD_CLONES_NO_FMA __attribute__((target_clones("avx2", "default")))
#else
#define HAPTICLOC_SIMD_CLONES
#define HAPTICLOC_SIMD_CLONES_NO_FMA
#endif
