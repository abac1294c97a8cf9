#pragma once
// Initial particle arrangements. Each returns positions, group membership and the natural box.
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "spam/core/box.hpp"
#include "spam/core/particles.hpp"

namespace spam {

template <int D>
struct Arrangement {
  Columns<D> x;
  Columns<D> v;  ///< initial velocities; empty: at rest
  Particles particles;
  Box<D> box;                                     ///< the natural cell (open on every axis)
  std::vector<std::array<std::size_t, 2>> bonds;  ///< bonded pairs (particle indices), if any
};

/// A one-dimensional chain x_i = i d, i = 1..N (the paper's Sec. III numbering), bonded to its
/// neighbours. Groups: "first" (particle 1), "interior", "last" (particle N). Natural box:
/// [d/2, N d + d/2), length N d, so that a periodic box makes particle N's right neighbour the
/// image of particle 1 (Eq. 10).
inline Arrangement<1> chain(std::size_t n, double spacing) {
  Arrangement<1> a;
  a.x.resize(1, Eigen::Index(n));
  a.particles.group_names = {"first", "interior", "last"};
  for (std::size_t i = 0; i < n; ++i) {
    a.x(0, Eigen::Index(i)) = double(i + 1) * spacing;
    a.particles.id.push_back(std::int64_t(i));
    a.particles.group.push_back(i == 0 ? 0 : i + 1 == n ? 2 : 1);
    if (i > 0) a.bonds.push_back({i - 1, i});
  }
  a.box.lo[0] = 0.5 * spacing;
  a.box.hi[0] = (double(n) + 0.5) * spacing;
  a.box.periodic[0] = false;
  return a;
}

/// Several chains on one line, left to right: chain k (groups "chain1", "chain2", ...) has
/// counts[k] particles at spacing d, bonded within the chain; consecutive chains are `gap` apart
/// (from the last particle of one to the first of the next). The first particle is at x = d.
inline Arrangement<1> chains(const std::vector<std::size_t>& counts, double spacing, double gap) {
  Arrangement<1> a;
  std::size_t n = 0;
  for (const std::size_t c : counts) n += c;
  a.x.resize(1, Eigen::Index(n));
  double x = spacing;
  std::size_t i = 0;
  for (std::size_t k = 0; k < counts.size(); ++k) {
    a.particles.group_names.push_back("chain" + std::to_string(k + 1));
    for (std::size_t m = 0; m < counts[k]; ++m, ++i) {
      if (m > 0) {
        x += spacing;
        a.bonds.push_back({i - 1, i});
      } else if (k > 0) {
        x += gap;
      }
      a.x(0, Eigen::Index(i)) = x;
      a.particles.id.push_back(std::int64_t(i));
      a.particles.group.push_back(std::uint8_t(k));
    }
  }
  a.box.lo[0] = 0.5 * spacing;
  a.box.hi[0] = x + 0.5 * spacing;
  a.box.periodic[0] = false;
  return a;
}

/// One particle at `position`, in group "particle" (the thermostated oscillator of Sec. II).
template <int D>
Arrangement<D> single(const Vec<D>& position) {
  Arrangement<D> a;
  a.x = position;
  a.particles.group_names = {"particle"};
  a.particles.id = {0};
  a.particles.group = {0};
  a.box.lo = position - Vec<D>::Ones();
  a.box.hi = position + Vec<D>::Ones();
  a.box.periodic.fill(false);
  return a;
}

/// A two-dimensional triangular lattice of nx columns and ny rows, nearest-neighbour spacing a:
/// row j at y = y0 + j a sqrt(3)/2, odd rows shifted by a/2. Its number density is
/// 2 / (sqrt 3 a^2) (sqrt(4/3) at a = 1, the stress-free density of Eq. 27). All particles are in
/// group "bulk". Natural box: x in [0, nx a) (periodic-compatible), y from y0 - a/2 to the top
/// row + a/2.
inline Arrangement<2> triangular(std::size_t nx, std::size_t ny, double a, double y0) {
  Arrangement<2> t;
  t.x.resize(2, Eigen::Index(nx * ny));
  t.particles.group_names = {"bulk"};
  const double row = a * std::sqrt(3.0) / 2.0;
  for (std::size_t j = 0; j < ny; ++j) {
    for (std::size_t i = 0; i < nx; ++i) {
      const std::size_t k = j * nx + i;
      t.x(0, Eigen::Index(k)) = (double(i) + 0.25 + (j % 2 ? 0.5 : 0.0)) * a;
      t.x(1, Eigen::Index(k)) = y0 + double(j) * row;
      t.particles.id.push_back(std::int64_t(k));
      t.particles.group.push_back(0);
    }
  }
  t.box.lo = Vec<2>(0.0, y0 - 0.5 * a);
  t.box.hi = Vec<2>(double(nx) * a, y0 + double(ny - 1) * row + 0.5 * a);
  t.box.periodic = {false, false};
  return t;
}

/// A square lattice of nx by ny particles, spacing a, the first at (a/2, a/2) + origin; group
/// "gas". Natural box: [origin, origin + (nx a, ny a)).
inline Arrangement<2> square(std::size_t nx, std::size_t ny, double a, const Vec<2>& origin) {
  Arrangement<2> t;
  t.x.resize(2, Eigen::Index(nx * ny));
  t.particles.group_names = {"gas"};
  for (std::size_t j = 0; j < ny; ++j) {
    for (std::size_t i = 0; i < nx; ++i) {
      const std::size_t k = j * nx + i;
      t.x.col(Eigen::Index(k)) = origin + Vec<2>((double(i) + 0.5) * a, (double(j) + 0.5) * a);
      t.particles.id.push_back(std::int64_t(k));
      t.particles.group.push_back(0);
    }
  }
  t.box.lo = origin;
  t.box.hi = origin + Vec<2>(double(nx) * a, double(ny) * a);
  t.box.periodic = {false, false};
  return t;
}

/// A face-centred cubic lattice of nx x ny x nz cubic cells of side a, four particles a cell at
/// (0, 0, 0), (a/2, a/2, 0), (a/2, 0, a/2), (0, a/2, a/2) from its corner (LAMMPS's `lattice
/// fcc`): number density 4 / a^3, nearest neighbours at a / sqrt 2; group "bulk". Natural box:
/// [0, n a) per axis (periodic-compatible).
inline Arrangement<3> fcc(std::size_t nx, std::size_t ny, std::size_t nz, double a) {
  Arrangement<3> t;
  t.x.resize(3, Eigen::Index(4 * nx * ny * nz));
  t.particles.group_names = {"bulk"};
  const Vec<3> basis[4] = {Vec<3>(0, 0, 0), Vec<3>(0.5, 0.5, 0), Vec<3>(0.5, 0, 0.5), Vec<3>(0, 0.5, 0.5)};
  std::size_t k = 0;
  for (std::size_t l = 0; l < nz; ++l)
    for (std::size_t j = 0; j < ny; ++j)
      for (std::size_t i = 0; i < nx; ++i)
        for (const Vec<3>& b : basis) {
          t.x.col(Eigen::Index(k)) = a * (Vec<3>(double(i), double(j), double(l)) + b);
          t.particles.id.push_back(std::int64_t(k++));
          t.particles.group.push_back(0);
        }
  t.box.lo = Vec<3>::Zero();
  t.box.hi = a * Vec<3>(double(nx), double(ny), double(nz));
  t.box.periodic = {false, false, false};
  return t;
}

}  // namespace spam
