#pragma once
// Velocity rescaling to a kinetic temperature (the paper's Eq. 28), a step operation: after each
// step the group's velocities are scaled so that sum m v^2 = n kT, n = D N_group.
#include <array>
#include <cmath>

#include "spam/core/step_operation.hpp"

namespace spam::md {

template <int D>
class VelocityRescale final : public StepOperation<D> {
 public:
  VelocityRescale(double kT, GroupSelector groups) : kT_(kT), groups_(std::move(groups)) {}
  std::string_view name() const override { return "rescale"; }
  bool distributed() const override { return true; }

  bool apply(System<D>& s, State<D>& y, double) override {
    auto v = y.v();
    const auto& g = s.particles().group;
    const std::size_t own = s.owned(y);
    std::array<double, 2> sums{0.0, 0.0};  // sum m v^2 and the degrees of freedom, over every rank
    for (std::size_t i = 0; i < own; ++i) {
      if (!groups_(g[i])) continue;
      sums[0] += s.mass(i) * v.col(Eigen::Index(i)).squaredNorm();
      sums[1] += D;
    }
    s.sum_over_ranks(sums);
    const auto [mv2, n] = sums;
    if (mv2 <= 0.0) return false;  // nothing moves: no direction to scale along
    const double f = std::sqrt(n * kT_ / mv2);
    for (std::size_t i = 0; i < own; ++i) {
      if (groups_(g[i])) v.col(Eigen::Index(i)) *= f;
    }
    return true;
  }

 private:
  double kT_;
  GroupSelector groups_;
};

}  // namespace spam::md
