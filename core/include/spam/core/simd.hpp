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
// multiply-adds), and each is bitwise repeatable. A few single instructions with no vector
// spelling (a comparison's lane bits and a byte shuffle for the neighbour build, a square root for
// the pair loop) are wrapped below.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#if __has_include(<unistd.h>)
#include <unistd.h>  // sysconf: the cache sizes
#endif

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#endif

namespace spam::simd {

using Double4 = double __attribute__((vector_size(32)));

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define SPAM_X86_SIMD 1  // the instruction wrappers below (lanes, compress, sqrt) exist
#define SPAM_TARGET_AVX2 __attribute__((target("avx2,fma")))
/// The processor runs AVX2 and FMA instructions (checked once).
inline bool avx2_supported() { return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"); }
#else
#define SPAM_X86_SIMD 0
#define SPAM_TARGET_AVX2
inline bool avx2_supported() { return false; }
#endif

/// Whether the AVX2 paths run: where the processor has it, unless turned off (tests compare the
/// two paths so).
inline bool& avx2() {
  static bool on = avx2_supported();
  return on;
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
namespace detail {
// The byte shuffle (pshufb control) that packs the entries of size W whose bits are set.
template <int W>
SPAM_TARGET_AVX2 inline __m128i compress_bytes(unsigned bits) {
  struct Table {
    alignas(16) std::uint8_t b[16][16];
  };
  static constexpr Table table = [] {
    Table t{};
    for (unsigned m = 0; m < 16; ++m) {
      int n = 0;
      for (int k = 0; k < 4; ++k) {
        if (!(m >> k & 1u)) continue;
        for (int w = 0; w < W; ++w) t.b[m][W * n + w] = std::uint8_t(W * k + w);
        ++n;
      }
      for (int q = W * n; q < 16; ++q) t.b[m][q] = 0x80;  // the rest zero
    }
    return t;
  }();
  return _mm_load_si128(reinterpret_cast<const __m128i*>(table.b[bits]));
}
}  // namespace detail

// Single instructions with no vector-extension spelling. They inline only into AVX2 code: a
// template that calls them is instantiated inside a SPAM_TARGET_AVX2 function marked
// [[gnu::flatten]] (always_inline would be refused in the template's own, baseline, context).

/// The lanes of a comparison's result (all bits set where true) as four bits, lane k at bit k.
SPAM_TARGET_AVX2 inline unsigned lanes(const Double4& mask) { return unsigned(_mm256_movemask_pd(__m256d(mask))); }

/// Packs the entries k of in[0..3] whose bit k is set in `bits` to out[0], out[1], ... (in
/// order), and returns their count: four 32-bit entries, or four bytes. All four slots of out
/// are written (those past the count are scratch, so the caller leaves room).
SPAM_TARGET_AVX2 inline unsigned compress(unsigned bits, const std::uint32_t* in, std::uint32_t* out) {
  _mm_storeu_si128(reinterpret_cast<__m128i*>(out),
                   _mm_shuffle_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(in)), detail::compress_bytes<4>(bits)));
  return unsigned(__builtin_popcount(bits));
}
SPAM_TARGET_AVX2 inline unsigned compress(unsigned bits, const std::uint8_t* in, std::uint8_t* out) {
  std::uint32_t four;
  std::memcpy(&four, in, 4);
  four = std::uint32_t(_mm_cvtsi128_si32(_mm_shuffle_epi8(_mm_cvtsi32_si128(int(four)), detail::compress_bytes<1>(bits))));
  std::memcpy(out, &four, 4);
  return unsigned(__builtin_popcount(bits));
}
/// The lanes' square roots (one instruction).
SPAM_TARGET_AVX2 inline Double4 sqrt(const Double4& x) { return Double4(_mm256_sqrt_pd(__m256d(x))); }
#else
inline Double4 sqrt(const Double4& x) { return Double4{std::sqrt(x[0]), std::sqrt(x[1]), std::sqrt(x[2]), std::sqrt(x[3])}; }
#endif
/// sqrt for one double, so that a formula templated on double or Double4 reads the same.
inline double sqrt(double x) { return std::sqrt(x); }

using Double2 = double __attribute__((vector_size(16)));

/// Four (x, y) pairs p[0..3] as the vectors of their x and of their y: four 16-byte loads and
/// four shuffles, where building each vector lane by lane takes eight loads.
[[gnu::always_inline]] inline void load_pairs(const double* const (&p)[4], Double4& x, Double4& y) {
  Double2 q[4];
  for (int l = 0; l < 4; ++l) std::memcpy(&q[l], p[l], sizeof q[l]);
  const Double4 a = __builtin_shufflevector(q[0], q[2], 0, 1, 2, 3);  // x0 y0 x2 y2
  const Double4 b = __builtin_shufflevector(q[1], q[3], 0, 1, 2, 3);  // x1 y1 x3 y3
  x = __builtin_shufflevector(a, b, 0, 4, 2, 6);
  y = __builtin_shufflevector(a, b, 1, 5, 3, 7);
}

/// p[l] -= (x[l], y[l]) for the four pairs, each one 16-byte load and store (the p[l] distinct).
[[gnu::always_inline]] inline void subtract_pairs(double* const (&p)[4], const Double4& x, const Double4& y) {
  const Double4 a = __builtin_shufflevector(x, y, 0, 4, 2, 6);  // x0 y0 x2 y2
  const Double4 b = __builtin_shufflevector(x, y, 1, 5, 3, 7);  // x1 y1 x3 y3
  const Double2 d[4] = {__builtin_shufflevector(a, a, 0, 1), __builtin_shufflevector(b, b, 0, 1), __builtin_shufflevector(a, a, 2, 3),
                        __builtin_shufflevector(b, b, 2, 3)};
  for (int l = 0; l < 4; ++l) {
    Double2 q;
    std::memcpy(&q, p[l], sizeof q);
    q -= d[l];
    std::memcpy(p[l], &q, sizeof q);
  }
}

/// f() compiled for AVX2: f is inlined into this AVX2 function (flatten), so that the loops in
/// it are vectorised four doubles wide. For streaming passes over the particles written as
/// plain loops. The lanes keep each sum's order; fused multiply-adds change the round-off, so the
/// results agree with f()'s to round-off (and are bitwise repeatable each).
template <class F>
SPAM_TARGET_AVX2 [[gnu::flatten]] inline auto call_avx2(F& f) {
  return f();
}
/// call_avx2(f) while avx2() is on, else f().
template <class F>
inline auto fastest(F&& f) {
  return avx2() ? call_avx2(f) : f();
}

/// {a0 + a1, a2 + a3, b0 + b1, b2 + b3}: of the squares of four (x, y) pairs held in a and b,
/// the four squared lengths, in order.
[[gnu::always_inline]] inline Double4 pair_sums(const Double4& a, const Double4& b) {
  return __builtin_shufflevector(a, b, 0, 2, 4, 6) + __builtin_shufflevector(a, b, 1, 3, 5, 7);
}

/// The lanes of a comparison's result as four bits, lane k at bit k, on any instruction set
/// (lanes() is the one AVX2 instruction for it).
using Mask4 = std::int64_t __attribute__((vector_size(32)));
[[gnu::always_inline]] inline unsigned lanes_of(const Mask4& m) {
  return unsigned(m[0] & 1) | unsigned(m[1] & 1) << 1 | unsigned(m[2] & 1) << 2 | unsigned(m[3] & 1) << 3;
}

/// The largest lane (lanes that are NaN never win), and 0 if none is above it.
[[gnu::always_inline]] inline double max_lane(const Double4& m) {
  double r = 0.0;
  for (int l = 0; l < 4; ++l) r = m[l] > r ? m[l] : r;
  return r;
}

/// Stores v at `to` (16-byte aligned, as every vector<double>'s data is) past the caches: a
/// non-temporal store, which does not first read the line it writes (as a plain store must, for
/// ownership). For passes that write arrays larger than the last cache level: what they write
/// would leave the caches before it is read again anyway. stream_fence() after a run of them.
/// Elsewhere than x86-64, a plain store.
[[gnu::always_inline]] inline void stream(double* to, const Double4& v) {
#if SPAM_X86_SIMD
  _mm_stream_pd(to, __m128d(Double2(__builtin_shufflevector(v, v, 0, 1))));
  _mm_stream_pd(to + 2, __m128d(Double2(__builtin_shufflevector(v, v, 2, 3))));
#else
  std::memcpy(to, &v, sizeof v);
#endif
}
/// Orders the streamed stores before what follows (their thread's; a team's barrier then makes
/// them everyone's).
inline void stream_fence() {
#if SPAM_X86_SIMD
  _mm_sfence();
#endif
}

/// The bytes a pass must touch before it streams its stores (stream()): the size of the last
/// cache level, as the system gives it (8 MiB where it does not). Tests lower it.
inline std::size_t& streaming_bytes() {
  static std::size_t bytes = [] {
    long b = 0;
#ifdef _SC_LEVEL3_CACHE_SIZE
    b = sysconf(_SC_LEVEL3_CACHE_SIZE);
    if (b <= 0) b = sysconf(_SC_LEVEL2_CACHE_SIZE);
#endif
    return b > 0 ? std::size_t(b) : std::size_t(8) << 20;
  }();
  return bytes;
}

/// The sum of the four lanes, in a fixed order.
[[gnu::always_inline]] inline double sum(const Double4& v) { return (v[0] + v[1]) + (v[2] + v[3]); }

}  // namespace spam::simd
