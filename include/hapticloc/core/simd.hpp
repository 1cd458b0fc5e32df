#pragma once
// HAPTICLOC_SIMD_CLONES: compile a hot loop for AVX2+FMA as well as the baseline x86-64 and pick at
// load time (GCC function multiversioning), so one portable binary uses the wider vectors where the
// CPU has them. Results may differ from the baseline clone in the last bits (FMA contraction); the
// tests' tolerances are far above that.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(HAPTICLOC_NO_SIMD_CLONES)
#define HAPTICLOC_SIMD_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define HAPTICLOC_SIMD_CLONES
#endif
