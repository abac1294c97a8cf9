#pragma once
// Smooth-particle interpolation onto a regular grid (the paper's Eqs. 22 and 30):
//   rho(r)   = sum_j m w(r_j - r),
//   rho v(r) = sum_j m w(r_j - r) v_j,
//   rho e(r) = sum_j m w(r_j - r) v_j^2 / 2,
// and any per-particle scalar F as rho F(r) = sum_j m F_j w(r_j - r). Grid points sit at cell
// centres of an n_0 x ... x n_{D-1} grid over the box; periodic axes wrap.
#include <array>
#include <cmath>
#include <string>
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

/// Calls f(i, r) for every grid point i within h of the position x, r = point - x (the minimum
/// image; periodic axes wrap, points beyond an open axis's grid are left out).
template <int D, class F>
void for_points_near(const Box<D>& box, const Grid<D>& grid, double h, const Vec<D>& x, F&& f) {
  const Vec<D> xj = box.wrap(x);
  // The grid points within h of the position: a box of cells around it.
  std::array<long, D> lo{}, span{};
  for (int a = 0; a < D; ++a) {
    lo[a] = long(std::ceil((xj[a] - h - grid.origin[a]) / grid.spacing[a]));
    span[a] = long(std::floor((xj[a] + h - grid.origin[a]) / grid.spacing[a])) - lo[a] + 1;
  }
  std::array<long, D> k{};
  std::size_t total = 1;
  for (int a = 0; a < D; ++a) total *= std::size_t(std::max(span[a], 0L));
  for (std::size_t c = 0; c < total; ++c) {
    std::size_t rest = c;
    Vec<D> r;
    bool inside = true;
    for (int a = 0; a < D; ++a) {
      long q = lo[a] + long(rest % std::size_t(span[a]));
      rest /= std::size_t(span[a]);
      r[a] = grid.origin[a] + double(q) * grid.spacing[a];
      if (box.periodic[a]) {
        q = ((q % long(grid.n[a])) + long(grid.n[a])) % long(grid.n[a]);
      } else if (q < 0 || q >= long(grid.n[a])) {
        inside = false;
      }
      k[a] = q;
    }
    if (!inside) continue;
    f(grid.index(k), box.minimum_image(Vec<D>(r - xj)));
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
