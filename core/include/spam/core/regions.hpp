#pragma once
// Regions of space and the lattices that fill them: the geometry of a scene built from shapes,
// as GenCase builds DualSPHysics scenes and LAMMPS's `region` with `create_atoms` builds atoms.
//
// A region answers whether a point lies inside it and how far it extends (its bounding box).
// Shapes: a box, a ball (a disc in 2D, a segment in 1D), a cylinder (3D), a polygon (2D).
// Combinations: union, intersection and difference (the first region less all the others).
// Points on a region's surface count as inside.
#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "spam/core/vec.hpp"

namespace spam {

template <int D>
struct Bounds {
  Vec<D> lo = Vec<D>::Constant(HUGE_VAL), hi = Vec<D>::Constant(-HUGE_VAL);
  bool empty() const { return !(lo.array() <= hi.array()).all(); }
  void include(const Bounds& b) {
    lo = lo.cwiseMin(b.lo);
    hi = hi.cwiseMax(b.hi);
  }
};

template <int D>
class Region {
 public:
  virtual ~Region() = default;
  virtual bool contains(const Vec<D>& x) const = 0;
  /// A box holding every point inside (empty for an empty intersection).
  virtual Bounds<D> bounds() const = 0;
};

template <int D>
using RegionPtr = std::unique_ptr<const Region<D>>;

template <int D>
class BoxRegion final : public Region<D> {
 public:
  BoxRegion(const Vec<D>& lo, const Vec<D>& hi) : b_{lo, hi} {}
  bool contains(const Vec<D>& x) const override { return (x.array() >= b_.lo.array()).all() && (x.array() <= b_.hi.array()).all(); }
  Bounds<D> bounds() const override { return b_; }

 private:
  Bounds<D> b_;
};

/// All points within `radius` of `centre`.
template <int D>
class BallRegion final : public Region<D> {
 public:
  BallRegion(const Vec<D>& centre, double radius) : c_(centre), r_(radius) {}
  bool contains(const Vec<D>& x) const override { return (x - c_).squaredNorm() <= r_ * r_; }
  Bounds<D> bounds() const override { return {c_ - Vec<D>::Constant(r_), c_ + Vec<D>::Constant(r_)}; }

 private:
  Vec<D> c_;
  double r_;
};

/// A right circular cylinder (3D): the points within `radius` of the segment from `start` to
/// `end`, between the planes through its ends normal to it.
class CylinderRegion final : public Region<3> {
 public:
  CylinderRegion(const Vec<3>& start, const Vec<3>& end, double radius) : a_(start), axis_(end - start), r_(radius) {
    if (!(axis_.squaredNorm() > 0.0)) throw std::invalid_argument("a cylinder needs start and end apart");
  }
  bool contains(const Vec<3>& x) const override {
    const Vec<3> d = x - a_;
    const double s = d.dot(axis_) / axis_.squaredNorm();  // 0 at start, 1 at end
    return s >= 0.0 && s <= 1.0 && (d - s * axis_).squaredNorm() <= r_ * r_;
  }
  Bounds<3> bounds() const override {
    // Each end's disc reaches r sqrt(1 - n_k^2) along axis k (n the unit axis).
    const Vec<3> n = axis_.normalized();
    const Vec<3> reach = r_ * (Vec<3>::Ones() - n.cwiseProduct(n)).cwiseMax(0.0).cwiseSqrt();
    const Vec<3> b = a_ + axis_;
    return {a_.cwiseMin(b) - reach, a_.cwiseMax(b) + reach};
  }

 private:
  Vec<3> a_, axis_;
  double r_;
};

/// A simple polygon (2D), its vertices in order (either sense); inside by the even-odd rule, so
/// that a self-crossing outline is not silently read as something else: see `simple()`.
class PolygonRegion final : public Region<2> {
 public:
  explicit PolygonRegion(std::vector<Vec<2>> vertices) : v_(std::move(vertices)) {
    if (v_.size() < 3) throw std::invalid_argument("a polygon needs at least three vertices");
    for (const Vec<2>& p : v_) b_.include({p, p});
  }
  bool contains(const Vec<2>& x) const override {
    bool inside = false;
    for (std::size_t i = 0, j = v_.size() - 1; i < v_.size(); j = i++) {
      const Vec<2>& a = v_[i];
      const Vec<2>& b = v_[j];
      if (on_segment(x, a, b)) return true;
      if ((a.y() > x.y()) != (b.y() > x.y()) && x.x() < (b.x() - a.x()) * (x.y() - a.y()) / (b.y() - a.y()) + a.x()) inside = !inside;
    }
    return inside;
  }
  Bounds<2> bounds() const override { return b_; }
  /// The first pair of edges that cross or touch other than at a shared vertex, as indices of
  /// their first vertices; {-1, -1} for a simple polygon. O(n^2): outlines are short.
  std::pair<long, long> crossing() const {
    const std::size_t n = v_.size();
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j) {
        if (j == i + 1 || (i == 0 && j == n - 1)) continue;  // neighbours share a vertex
        if (segments_meet(v_[i], v_[(i + 1) % n], v_[j], v_[(j + 1) % n])) return {long(i), long(j)};
      }
    return {-1, -1};
  }

 private:
  static double cross(const Vec<2>& o, const Vec<2>& a, const Vec<2>& b) { return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x(); }
  static bool on_segment(const Vec<2>& p, const Vec<2>& a, const Vec<2>& b) {
    const double scale = (b - a).squaredNorm();
    return std::abs(cross(a, b, p)) <= 1e-12 * scale && (p - a).dot(p - b) <= 0.0;
  }
  static bool segments_meet(const Vec<2>& a, const Vec<2>& b, const Vec<2>& c, const Vec<2>& d) {
    const double d1 = cross(c, d, a), d2 = cross(c, d, b), d3 = cross(a, b, c), d4 = cross(a, b, d);
    if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return true;
    return on_segment(a, c, d) || on_segment(b, c, d) || on_segment(c, a, b) || on_segment(d, a, b);
  }
  std::vector<Vec<2>> v_;
  Bounds<2> b_;
};

/// Union, intersection, or difference (the first less the union of the rest) of regions.
template <int D>
class CompoundRegion final : public Region<D> {
 public:
  enum class Op { union_of, intersection, difference };
  CompoundRegion(Op op, std::vector<RegionPtr<D>> parts) : op_(op), parts_(std::move(parts)) {
    if (parts_.size() < 2) throw std::invalid_argument("a combination needs at least two regions");
  }
  bool contains(const Vec<D>& x) const override {
    switch (op_) {
      case Op::union_of:
        return std::any_of(parts_.begin(), parts_.end(), [&](const auto& r) { return r->contains(x); });
      case Op::intersection:
        return std::all_of(parts_.begin(), parts_.end(), [&](const auto& r) { return r->contains(x); });
      case Op::difference:
        return parts_[0]->contains(x) && std::none_of(parts_.begin() + 1, parts_.end(), [&](const auto& r) { return r->contains(x); });
    }
    return false;
  }
  Bounds<D> bounds() const override {
    if (op_ == Op::difference) return parts_[0]->bounds();
    Bounds<D> b = parts_[0]->bounds();
    for (std::size_t k = 1; k < parts_.size(); ++k) {
      const Bounds<D> p = parts_[k]->bounds();
      if (op_ == Op::union_of) {
        b.include(p);
      } else {
        b.lo = b.lo.cwiseMax(p.lo);
        b.hi = b.hi.cwiseMin(p.hi);
      }
    }
    return b;
  }

 private:
  Op op_;
  std::vector<RegionPtr<D>> parts_;
};

/// The lattices a region is filled with, and the volume (length, area) each site stands for.
enum class FillLattice { cubic, triangular, fcc };

template <int D>
double site_volume(FillLattice l, double a) {
  switch (l) {
    case FillLattice::triangular: return std::sqrt(3.0) / 2.0 * a * a;  // 2D: rows sqrt(3)/2 a apart
    case FillLattice::fcc: return a * a * a / 4.0;                      // 3D: four sites a cubic cell
    case FillLattice::cubic: break;
  }
  return std::pow(a, D);
}

/// The sites of a lattice of spacing `a` (the nearest-neighbour distance, or for fcc the cubic
/// cell's side) anchored at `origin` that lie inside `region`, in row order (x fastest).
/// Sites sit half a spacing in from the anchor, so that a box region [lo, hi] anchored at lo
/// holds whole rows of particles each standing for its share of the box, as the square lattice
/// does: cubic sites at origin + (i + 1/2) a; triangular rows at y = origin + (j + 1/2) sqrt(3)/2 a,
/// every other row shifted by a/2; fcc cells of side a with their four sites offset by a/4.
/// The lattice covers the region's bounding box; `reserve` is a guess of the count.
template <int D>
std::vector<Vec<D>> fill_region(const Region<D>& region, FillLattice lattice, double a, const Vec<D>& origin) {
  const Bounds<D> b = region.bounds();
  std::vector<Vec<D>> out;
  if (b.empty()) return out;
  // Cell steps per axis and the sites of one cell, in units of the steps.
  Vec<D> step = Vec<D>::Constant(a);
  std::vector<Vec<D>> basis;
  if (lattice == FillLattice::triangular) {
    if constexpr (D == 2) {
      step = Vec<2>(a, std::sqrt(3.0) * a);  // two rows a cell
      basis = {Vec<2>(0.25, 0.25), Vec<2>(0.75, 0.75)};
    }
  } else if (lattice == FillLattice::fcc) {
    if constexpr (D == 3) basis = {Vec<3>(0.25, 0.25, 0.25), Vec<3>(0.75, 0.75, 0.25), Vec<3>(0.75, 0.25, 0.75), Vec<3>(0.25, 0.75, 0.75)};
  } else {
    basis = {Vec<D>::Constant(0.5)};
  }
  if (basis.empty()) throw std::invalid_argument("this lattice does not exist in this dimension");
  // Cells from the one holding the bounds' low corner to the one holding the high corner.
  std::array<long, D> first{}, count{};
  double cells = 1.0;
  for (int k = 0; k < D; ++k) {
    first[std::size_t(k)] = long(std::floor((b.lo[k] - origin[k]) / step[k])) - 1;
    count[std::size_t(k)] = long(std::ceil((b.hi[k] - origin[k]) / step[k])) + 1 - first[std::size_t(k)];
    cells *= double(count[std::size_t(k)]);
  }
  if (!(cells <= 1e10)) throw std::invalid_argument("the region holds more than 1e10 lattice cells");
  std::array<long, D> c{};
  for (long n = 0; n < long(cells); ++n) {
    long rest = n;
    for (int k = 0; k < D; ++k) {
      c[std::size_t(k)] = first[std::size_t(k)] + rest % count[std::size_t(k)];
      rest /= count[std::size_t(k)];
    }
    for (const Vec<D>& s : basis) {
      Vec<D> x;
      for (int k = 0; k < D; ++k) x[k] = origin[k] + (double(c[std::size_t(k)]) + s[k]) * step[k];
      if (region.contains(x)) out.push_back(x);
    }
  }
  // Row order: sort by the highest axis first, then down to x (the triangular basis interleaves).
  std::sort(out.begin(), out.end(), [](const Vec<D>& p, const Vec<D>& q) {
    for (int k = D - 1; k >= 0; --k)
      if (p[k] != q[k]) return p[k] < q[k];
    return false;
  });
  return out;
}

}  // namespace spam
