#pragma once
// Four doubles as one value, for the pair loops' vector path, and the one instruction set that
// path is compiled for besides the baseline: AVX2 with FMA (x86-64 since 2013).
//
// The build targets the baseline x86-64 (SSE2), so that a binary runs on any x86-64 machine. A
// loop that gains from wider vectors is written once on Double4 (GCC's vector extension: + - * /
// and comparisons lane by lane, `mask ? a : b` a lane-wise select) and compiled twice: in a
// function marked SPAM_TARGET_AVX2, called while avx2() is true (the processor has it), and in a
// plain one for the others. This is how GROMACS and NumPy pick their kernels at run time, with one
// source. Results of the two differ in round-off only (the order of a few sums; fused
// multiply-adds), and each is bitwise repeatable.
#include <cstddef>

namespace spam::simd {

using Double4 = double __attribute__((vector_size(32)));

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define SPAM_TARGET_AVX2 __attribute__((target("avx2,fma")))
/// The processor runs AVX2 and FMA instructions (checked once).
inline bool avx2_supported() { return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"); }
#else
#define SPAM_TARGET_AVX2
inline bool avx2_supported() { return false; }
#endif

/// Whether the AVX2 paths run: where the processor has it, unless turned off (tests compare the
/// two paths so).
inline bool& avx2() {
  static bool on = avx2_supported();
  return on;
}

/// The sum of the four lanes, in a fixed order.
[[gnu::always_inline]] inline double sum(const Double4& v) { return (v[0] + v[1]) + (v[2] + v[3]); }

}  // namespace spam::simd
