#pragma once
// Shape of a gravitational column (Sec. VI, Fig. 8), as thermo columns (and the front of any
// spreading body, below):
//   column_height   the 99th percentile of y: the height of the bulk, ignoring evaporated
//                   particles above it;
//   front_position  the 99th percentile of |x - x_c|, x_c the middle of the box along x: how far
//                   the column reaches sideways from its centre (half its width while confined).
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "spam/core/diagnostic.hpp"

namespace spam::md {

/// The q-quantile of v (0 <= q <= 1), by partial sorting of a copy.
inline double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const auto k = std::size_t(std::floor(q * double(v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
  return v[k];
}

template <int D>
class ColumnShape final : public Diagnostic<D> {
  static_assert(D >= 2, "a column needs a lateral and a vertical axis");

 public:
  explicit ColumnShape(double centre) : centre_(centre) {}
  std::string_view name() const override { return "column"; }
  std::vector<std::string> columns() const override { return {"column_height", "front_position"}; }
  bool distributed() const override { return true; }  // (the quantiles of every rank's particles, at rank 0)
  void values(System<D>& s, const State<D>& y, double, std::vector<double>& out) override {
    std::vector<double> h(s.owned(y)), w(s.owned(y));
    for (std::size_t i = 0; i < h.size(); ++i) {
      h[i] = y.x()(D - 1, Eigen::Index(i));
      w[i] = std::abs(y.x()(0, Eigen::Index(i)) - centre_);
    }
    out.push_back(quantile(s.gather_at_root(std::move(h)), 0.99));
    out.push_back(quantile(s.gather_at_root(std::move(w)), 0.99));
  }

 private:
  double centre_;
};

/// The front of a spreading body along one axis, as a thermo column `name`: the q-quantile of
/// the particles' coordinate along `axis` (the leading particle at q = 1), or, with direction -1,
/// of minus it (a front moving towards lower coordinates, reported as the coordinate). Nothing
/// about the body's centre is assumed (a dam break's surge front from a wall, a column collapsing
/// to one side); q below 1 ignores the leading (1 - q) of the particles (spray).
template <int D>
class Front final : public Diagnostic<D> {
 public:
  Front(std::string name, int axis, int direction, double q, GroupSelector groups = {})
      : name_(std::move(name)), axis_(axis), direction_(direction), q_(q), groups_(std::move(groups)) {}
  std::string_view name() const override { return "front"; }
  std::vector<std::string> columns() const override { return {name_}; }
  bool distributed() const override { return true; }  // (the quantile of every rank's particles, at rank 0)
  void values(System<D>& s, const State<D>& y, double, std::vector<double>& out) override {
    std::vector<double> x;
    x.reserve(s.owned(y));
    for (std::size_t i = 0; i < s.owned(y); ++i)
      if (groups_(s.particles().group[i])) x.push_back(direction_ * y.x()(axis_, Eigen::Index(i)));
    x = s.gather_at_root(std::move(x));
    out.push_back(x.empty() ? 0.0 : direction_ * quantile(std::move(x), q_));
  }

 private:
  std::string name_;
  int axis_, direction_;
  double q_;
  GroupSelector groups_;  // the spreading body's particles (every particle by default)
};

}  // namespace spam::md
