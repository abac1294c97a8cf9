#pragma once
// The pair loop of the smooth-particle terms: every pair of the shared half neighbour list
// closer than the kernel range, with its minimum-image separation.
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

/// The same for every listed pair.
template <int D, class F>
void for_pairs_within(const Context<D>& c, const State<D>& y, double range, F&& f) {
  for_pairs_within(c, y, range, 0, y.particles(), std::forward<F>(f));
}

}  // namespace spam::sph
