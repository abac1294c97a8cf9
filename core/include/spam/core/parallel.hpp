#pragma once
// Threads for the pair loops, repeatable bit for bit.
//
// A half neighbour list gives each pair once, and a pair writes to both of its particles: two
// threads taking different particles i may write to the same j. scatter_add() gives every thread
// a contiguous, fixed chunk of the particles and its own zeroed copy of the output (thread 0
// writes into the output itself), then adds the copies into the output in thread order. For a
// fixed thread count every sum is therefore taken in the same order in every run: results are
// bitwise repeatable. Another thread count splits the sums differently: results then agree to
// round-off. With one thread the loop is the serial loop, unchanged, and no OpenMP region is
// entered (GCC's runtime wakes its team through a system call at every region, even a team of
// one: twice a step, that was 2-3% of a 5000-particle MD run).
#include <omp.h>

#include <algorithm>
#include <cstddef>
#include <span>
#include <utility>
#include <vector>

#include "spam/core/simd.hpp"

namespace spam {

/// The fewest particles a thread is given: below it a loop uses fewer threads, since a parallel
/// region costs some microseconds (and OpenMP's waiting threads spin) while small loops take
/// less. Tests lower it to thread small scenes.
inline std::size_t& particles_per_thread() {
  static std::size_t k = 2000;
  return k;
}

/// The threads a parallel region over n particles uses: OpenMP's setting (--threads,
/// OMP_NUM_THREADS), or fewer for small n.
inline int thread_count(std::size_t n) {
  if (omp_in_parallel()) return 1;
  const std::size_t by_size = std::max<std::size_t>(1, n / std::max<std::size_t>(1, particles_per_thread()));
  return int(std::min<std::size_t>(std::size_t(omp_get_max_threads()), by_size));
}

/// Thread t's share [begin, end) of [0, n) among `threads`: contiguous and fixed for a fixed count.
inline std::pair<std::size_t, std::size_t> chunk(std::size_t n, int t, int threads) {
  const std::size_t T = std::size_t(threads), q = n / T, r = n % T, k = std::size_t(t);
  const std::size_t begin = k * q + std::min(k, r);
  return {begin, begin + q + (k < r ? 1 : 0)};
}

/// Thread t's share of [0, n) balanced by work: `rows` holds n + 1 prefix sums (rows[i] the pairs
/// listed before particle i, NeighbourList::row_starts()), and a particle's work is taken as one
/// plus its pairs. The boundaries fall where the work passes t / threads of its total, so that a
/// scene of uneven density (a free expansion) gives each thread about the same number of pairs.
/// Contiguous and fixed for a fixed count and list.
inline std::pair<std::size_t, std::size_t> balanced_chunk(std::span<const std::size_t> rows, int t, int threads) {
  const std::size_t n = rows.size() - 1, total = rows[n] + n;
  const auto boundary = [&](int k) {  // the first i whose work before it reaches k / threads of the total
    if (k >= threads) return n;
    const std::size_t target = total / std::size_t(threads) * std::size_t(k) + total % std::size_t(threads) * std::size_t(k) / std::size_t(threads);
    std::size_t lo = 0, hi = n;
    while (lo < hi) {
      const std::size_t mid = lo + (hi - lo) / 2;
      if (rows[mid] + mid < target) lo = mid + 1; else hi = mid;
    }
    return lo;
  };
  return {boundary(t), boundary(t + 1)};
}

/// Private copies of an output, kept between calls so that they are allocated once.
using ScatterScratch = std::vector<std::vector<double>>;

/// Runs body(begin, end, out) on every thread's chunk of the particles [0, n), where `out` is
/// `output` itself for thread 0 and a zeroed copy of it for the others, then adds the copies into
/// `output` in thread order. body may write to any element of its `out`. The chunks are
/// balanced by the pairs of a neighbour list's rows (`rows`, n + 1 prefix sums: balanced_chunk),
/// or equal in particles where `rows` is empty.
///
/// `stride`, where nonzero, says that body writes only at or above out[stride * begin]: a half
/// list's rows i write to i and to their partners j > i, which for an output laid out particle
/// by particle, `stride` entries each, is at or above i's first entry. A copy is then zeroed and
/// added back from there on only (with two threads, half of it: at 10^6 2D particles 8 of 16 MB
/// each way, every step).
template <class Body>
void scatter_add(std::size_t n, std::span<double> output, ScatterScratch& scratch, Body&& body, std::span<const std::size_t> rows = {},
                 std::size_t stride = 0) {
  const int threads = thread_count(n);
  if (threads == 1) {
    body(std::size_t{0}, n, output);
    return;
  }
  scratch.resize(std::size_t(threads - 1));
  const auto share = [&](int t) { return rows.size() == n + 1 ? balanced_chunk(rows, t, threads) : chunk(n, t, threads); };
  // The first entry thread t's rows may write (its copy's part in use).
  const auto first_written = [&](int t) { return stride ? std::min(output.size(), stride * share(t).first) : std::size_t{0}; };
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num();
    const auto [begin, end] = share(t);
    if (t == 0) {
      body(begin, end, output);
    } else {
      std::vector<double>& mine = scratch[std::size_t(t - 1)];
      if (mine.size() != output.size()) {
        mine.assign(output.size(), 0.0);
      } else {  // below its first written entry it is neither written nor read
        std::fill(mine.begin() + std::ptrdiff_t(first_written(t)), mine.end(), 0.0);
      }
      body(begin, end, std::span<double>(mine));
    }
#pragma omp barrier
    const auto [lo, hi] = chunk(output.size(), t, threads);
    for (int s = 1; s < threads; ++s) {
      const std::vector<double>& other = scratch[std::size_t(s - 1)];
      for (std::size_t k = std::max(lo, first_written(s)); k < hi; ++k) output[k] += other[k];
    }
  }
}

/// part(begin, end) on every thread's chunk of the particles [0, n), the results (of any type:
/// a double, an array of them) combined in thread order: bitwise repeatable for a fixed thread
/// count. As in scatter_add, `rows` (n + 1 prefix sums of a neighbour list's pairs) balances the
/// chunks by pairs; without it they hold equal numbers of particles.
template <class Part, class Combine>
auto parallel_reduce(std::size_t n, Part&& part, Combine&& combine, std::span<const std::size_t> rows = {}) {
  const int threads = thread_count(n);
  if (threads == 1) return part(std::size_t{0}, n);
  using Result = decltype(part(std::size_t{0}, n));
  std::vector<Result> parts(std::size_t(threads), Result{});
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num();
    const auto [begin, end] = rows.size() == n + 1 ? balanced_chunk(rows, t, threads) : chunk(n, t, threads);
    parts[std::size_t(t)] = part(begin, end);
  }
  auto r = parts[0];
  for (std::size_t t = 1; t < parts.size(); ++t) r = combine(r, parts[t]);
  return r;
}

/// The sum over the particles [0, n) of part(begin, end) over every thread's chunk (balanced by
/// `rows` if given, as in parallel_reduce).
template <class Part>
double parallel_sum(std::size_t n, Part&& part, std::span<const std::size_t> rows = {}) {
  return parallel_reduce(n, part, [](double a, double b) { return a + b; }, rows);
}

/// The largest of part(begin, end) over every thread's chunk: a maximum is exact, so the same
/// for any thread count.
template <class Part>
double parallel_max(std::size_t n, Part&& part) {
  return parallel_reduce(n, part, [](double a, double b) { return std::max(a, b); });
}

/// The largest of f(i) (and 0) for i in [begin, end), each f(i) called once, in increasing i.
/// Four running maxima, so that one comparison need not wait for the one before (a single
/// running maximum is a chain of dependent instructions, about 4 cycles an element). A NaN f(i)
/// never wins, as with one maximum. The result is exact: the same for any chunking.
template <class F>
[[gnu::always_inline]] inline double max_over(std::size_t begin, std::size_t end, F&& f) {
  double m[4] = {};
  std::size_t i = begin;
  for (; i + 4 <= end; i += 4) {
    for (std::size_t l = 0; l < 4; ++l) {
      const double v = f(i + l);
      m[l] = v > m[l] ? v : m[l];
    }
  }
  for (; i < end; ++i) {
    const double v = f(i);
    m[0] = v > m[0] ? v : m[0];
  }
  return std::max(std::max(m[0], m[1]), std::max(m[2], m[3]));
}

/// max_over for 2D vectors, four particles at a time: four(i, d) writes the (x, y) of particles
/// i..i+3 into d[0] and d[1] (two simd::Double4), whose squared lengths are compared lane by lane;
/// one(i), max_over's f, does the rest. The same maximum as max_over(begin, end, one).
template <class Four, class One>
[[gnu::always_inline]] inline double max_over_fours(std::size_t begin, std::size_t end, Four&& four, One&& one) {
  simd::Double4 m = {};
  std::size_t i = begin;
  for (; i + 4 <= end; i += 4) {
    simd::Double4 d[2];
    four(i, d);
    const simd::Double4 s = simd::pair_sums(d[0] * d[0], d[1] * d[1]);
    m = s > m ? s : m;
  }
  return std::max(simd::max_lane(m), max_over(i, end, one));
}

/// f(i) for every i in [0, n), spread over the threads (f writes to i's own data only).
template <class F>
void parallel_for(std::size_t n, F&& f) {
  const int threads = thread_count(n);
  if (threads == 1) {
    for (std::size_t i = 0; i < n; ++i) f(i);
    return;
  }
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::size_t i = 0; i < n; ++i) f(i);
}

/// out = in (of the same size), on the threads.
inline void parallel_copy(std::span<double> out, std::span<const double> in) {
  double* const o = out.data();
  const double* const i = in.data();
  parallel_for(out.size(), [=](std::size_t k) { o[k] = i[k]; });
}

}  // namespace spam
