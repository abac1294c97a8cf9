#pragma once
// The pair loops of the smooth-particle terms: every pair of the shared half neighbour list
// closer than the kernel range, with its minimum-image separation; and the row walk of their
// vector paths, a row's partners four at a time.
#include "spam/core/term.hpp"

namespace spam::sph {

/// f(i, j, r = x_i - x_j, |r|^2) for every listed pair (j > i) with |r| < range and i in
/// [begin, end).
template <int D, class F>
void for_pairs_within(const Context<D>& c, const State<D>& y, double range, std::size_t begin, std::size_t end, F&& f) {
  const double* x = y.x().data();
  const double range2 = range * range;
  for (std::size_t i = begin; i < end; ++i) {
    c.neighbours->for_each_neighbour(i, x, [&](std::uint32_t j, const Vec<D>& r) {
      const double r2 = r.squaredNorm();
      if (r2 < range2) f(i, std::size_t(j), r, r2);
    });
  }
}

/// The vector pair loops' walk over the rows i in [begin, end) of a list whose images are exact:
/// start(i), then four(j, r, r2) on i's partners four at a time (spam::four_partners: indices,
/// simd::Double4 separations and squared lengths), one(j, r, r2) on each of the rest (r a
/// double[D], computed as for_each_neighbour computes it), and done(i). Every listed partner
/// comes, within the bodies' cutoff or not: they select or test.
template <int D, class Start, class Four, class One, class Done>
[[gnu::always_inline]] inline void walk_rows_by_four(const NeighbourList<D>& nl, const double* __restrict x, std::size_t begin, std::size_t end,
                                                     Start&& start, Four&& four, One&& one, Done&& done) {
  const Vec<D>* __restrict offset = nl.image_offsets();
  for (std::size_t i = begin; i < end; ++i) {
    double xi[D];
    for (int k = 0; k < D; ++k) xi[k] = x[D * i + std::size_t(k)];
    start(i);
    const auto row = nl.row(i);
    std::size_t n = 0;
    for (; n + 4 <= row.size; n += 4) {
      std::size_t j[4];
      simd::Double4 r[D], r2;
      four_partners<D>(x, xi, row, offset, n, j, r, r2);
      four(j, r, r2);
    }
    for (; n < row.size; ++n) {
      const std::size_t j = row.j[n];
      double r[D], r2 = 0.0;
      for (int k = 0; k < D; ++k) {
        r[k] = (xi[k] - x[D * j + std::size_t(k)]) + offset[row.image[n]][k];
        r2 += r[k] * r[k];
      }
      one(j, r, r2);
    }
    done(i);
  }
}

/// The same for every listed pair.
template <int D, class F>
void for_pairs_within(const Context<D>& c, const State<D>& y, double range, F&& f) {
  for_pairs_within(c, y, range, 0, y.particles(), std::forward<F>(f));
}

}  // namespace spam::sph
