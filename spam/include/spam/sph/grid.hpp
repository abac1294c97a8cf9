#pragma once
// Smooth-particle interpolation onto a regular grid (the paper's Eqs. 22 and 30):
//   rho(r)   = sum_j m w(r_j - r),
//   rho v(r) = sum_j m w(r_j - r) v_j,
//   rho e(r) = sum_j m w(r_j - r) v_j^2 / 2,
// and any per-particle scalar F as rho F(r) = sum_j m F_j w(r_j - r). Grid points sit at cell
// centres of an n_0 x ... x n_{D-1} grid over the box; periodic axes wrap.
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "spam/core/box.hpp"
#include "spam/sph/lucy.hpp"

namespace spam::sph {

template <int D>
struct Grid {
  std::array<std::size_t, D> n{};
  Vec<D> origin, spacing;  ///< first grid point (a cell centre) and the cell size
  std::size_t points() const {
    std::size_t p = 1;
    for (const auto k : n) p *= k;
    return p;
  }
  /// Point index of the multi-index k (axis 0 fastest, as VTK image data orders points).
  std::size_t index(const std::array<long, D>& k) const {
    std::size_t i = 0;
    for (int a = D - 1; a >= 0; --a) i = i * n[a] + std::size_t(k[a]);
    return i;
  }
};

template <int D>
Grid<D> grid_over(const Box<D>& box, const std::array<std::size_t, D>& cells) {
  Grid<D> g;
  g.n = cells;
  for (int a = 0; a < D; ++a) {
    g.spacing[a] = (box.hi[a] - box.lo[a]) / double(cells[a]);
    g.origin[a] = box.lo[a] + 0.5 * g.spacing[a];
  }
  return g;
}

/// Density, momentum density and lab-frame kinetic energy density (Eq. 22) on the grid, plus
/// rho F for each extra per-particle scalar in `scalars` (each of length N).
template <int D>
struct GridFields {
  Grid<D> grid;
  std::vector<double> density, energy;  // one per point
  std::vector<double> momentum;         // D per point
  std::vector<std::vector<double>> scalars;
};

/// A grid of its own extent [lo, hi] (a probe region of the case), its points at cell centres.
template <int D>
Grid<D> grid_over(const Vec<D>& lo, const Vec<D>& hi, const std::array<std::size_t, D>& cells) {
  Box<D> b;
  b.lo = lo;
  b.hi = hi;
  return grid_over<D>(b, cells);
}

/// Whether the grid covers the box's period along axis a exactly (its indices then wrap).
template <int D>
bool spans_period(const Box<D>& box, const Grid<D>& grid, int a) {
  const double L = box.hi[a] - box.lo[a], tol = 1e-12 * L;
  return box.periodic[a] && std::abs(grid.origin[a] - 0.5 * grid.spacing[a] - box.lo[a]) <= tol &&
         std::abs(double(grid.n[a]) * grid.spacing[a] - L) <= tol;
}

namespace detail {
// Axis A of the walk over the grid points near xj: the axes above A have fixed the point's
// index so far (`index`), its separation components and their squared sum; A's own points
// follow, and for each the axes below (axis 0 innermost, as VTK orders the points). A row
// farther than h from xj ends the walk along it (with a margin, so that a point at the edge
// still reaches f, whose weight is zero there).
template <int D, int A, class F>
[[gnu::always_inline]] inline void walk_axis(const Grid<D>& grid, const std::array<long, D>& lo, const std::array<long, D>& span,
                                             const std::array<bool, D>& wraps, const std::array<std::size_t, D>& stride, const Vec<D>& xj,
                                             double h2, std::size_t index, double r2, Vec<D>& d, F& f) {
  for (long c = 0; c < span[A]; ++c) {
    long q = lo[A] + c;
    d[A] = grid.origin[A] + double(q) * grid.spacing[A] - xj[A];
    const double r2a = r2 + d[A] * d[A];
    if (r2a > h2) continue;
    if (wraps[A]) {
      q = ((q % long(grid.n[A])) + long(grid.n[A])) % long(grid.n[A]);
    } else if (q < 0 || q >= long(grid.n[A])) {
      continue;
    }
    const std::size_t i = index + std::size_t(q) * stride[A];
    if constexpr (A == 0) {
      f(i, std::as_const(d));
    } else {
      walk_axis<D, A - 1>(grid, lo, span, wraps, stride, xj, h2, i, r2a, d, f);
    }
  }
}

// The points within h of xj, a position wrapped on the axes in `wraps` (whose indices wrap)
// and as given on the others: f(i, r), r = point - xj. The grid points are taken with their
// unwrapped coordinates, so r is the short separation itself (the minimum image while h is
// under half the period, which the walk requires of a wrapping axis).
template <int D, class F>
void points_near(const Grid<D>& grid, double h, const Vec<D>& xj, const std::array<bool, D>& wraps, F& f) {
  std::array<long, D> lo{}, span{};
  std::array<std::size_t, D> stride{};
  std::size_t s = 1;
  for (int a = 0; a < D; ++a) {
    lo[a] = long(std::ceil((xj[a] - h - grid.origin[a]) / grid.spacing[a]));
    span[a] = long(std::floor((xj[a] + h - grid.origin[a]) / grid.spacing[a])) - lo[a] + 1;
    stride[a] = s;
    s *= grid.n[a];
  }
  Vec<D> d;
  walk_axis<D, D - 1>(grid, lo, span, wraps, stride, xj, h * h * (1.0 + 1e-9), 0, 0.0, d, f);
}
}  // namespace detail

/// Calls f(i, r) for every grid point i within h of the position x, r = point - x. On a
/// periodic axis the grid spans exactly, its indices wrap (r the minimum image); on one where
/// the grid has an extent of its own, every periodic image of x within h of it is visited; grid
/// points beyond an open axis's grid are left out.
template <int D, class F>
void for_points_near(const Box<D>& box, const Grid<D>& grid, double h, const Vec<D>& x, F&& f) {
  const Vec<D> xj = box.wrap(x);
  std::array<bool, D> wraps{};
  bool images = false;
  for (int a = 0; a < D; ++a) {
    wraps[a] = spans_period(box, grid, a);
    images = images || (box.periodic[a] && !wraps[a]);
  }
  for (int a = 0; a < D; ++a)
    if (wraps[a] && !(2.0 * h < box.hi[a] - box.lo[a]))
      throw std::invalid_argument("a grid field's range h must be under half the period of every periodic axis");
  if (!images) return detail::points_near<D>(grid, h, xj, wraps, f);
  // The images of x along the periodic axes with a grid of their own extent.
  std::array<long, D> first{}, count{};
  std::size_t total = 1;
  for (int a = 0; a < D; ++a) {
    count[a] = 1;
    if (!box.periodic[a] || wraps[a]) continue;
    const double L = box.hi[a] - box.lo[a];
    const double from = grid.origin[a] - 0.5 * grid.spacing[a] - h, to = grid.origin[a] + (double(grid.n[a]) - 0.5) * grid.spacing[a] + h;
    first[a] = long(std::ceil((from - xj[a]) / L));
    count[a] = std::max(0L, long(std::floor((to - xj[a]) / L)) - first[a] + 1);
    total *= std::size_t(count[a]);
  }
  for (std::size_t c = 0; c < total; ++c) {
    std::size_t rest = c;
    Vec<D> image = xj;
    for (int a = 0; a < D; ++a) {
      if (count[a] <= 0) continue;
      const long m = first[a] + long(rest % std::size_t(count[a]));
      rest /= std::size_t(count[a]);
      if (box.periodic[a] && !wraps[a]) image[a] += double(m) * (box.hi[a] - box.lo[a]);
    }
    detail::points_near<D>(grid, h, image, wraps, f);
  }
}

template <int D>
GridFields<D> interpolate(const Box<D>& box, const Grid<D>& grid, const Lucy<D>& w, double mass, ConstColumnsMap<D> x,
                          ConstColumnsMap<D> v, const std::vector<std::vector<double>>& scalars = {}) {
  GridFields<D> f;
  f.grid = grid;
  const std::size_t p = grid.points();
  f.density.assign(p, 0.0);
  f.energy.assign(p, 0.0);
  f.momentum.assign(D * p, 0.0);
  f.scalars.assign(scalars.size(), std::vector<double>(p, 0.0));
  for (Eigen::Index j = 0; j < x.cols(); ++j) {
    for_points_near(box, grid, w.range(), Vec<D>(x.col(j)), [&](std::size_t i, const Vec<D>& r) {
      const double wj = mass * w.value(r.norm());
      if (wj == 0.0) return;
      f.density[i] += wj;
      f.energy[i] += wj * 0.5 * v.col(j).squaredNorm();
      for (int a = 0; a < D; ++a) f.momentum[D * i + a] += wj * v(a, j);
      for (std::size_t s = 0; s < scalars.size(); ++s) f.scalars[s][i] += wj * scalars[s][std::size_t(j)];
    });
  }
  return f;
}

}  // namespace spam::sph
