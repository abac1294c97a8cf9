#pragma once
// Velocity rescaling to a kinetic temperature (the paper's Eq. 28), a step operation: after each
// step the group's velocities are scaled so that sum m v^2 = n kT, n = D N_group.
#include <cmath>

#include "spam/core/step_operation.hpp"

namespace spam::md {

template <int D>
class VelocityRescale final : public StepOperation<D> {
 public:
  VelocityRescale(double kT, GroupSelector groups) : kT_(kT), groups_(std::move(groups)) {}
  std::string_view name() const override { return "rescale"; }

  bool apply(System<D>& s, State<D>& y, double) override {
    auto v = y.v();
    const auto& g = s.particles().group;
    double mv2 = 0.0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < y.particles(); ++i) {
      if (!groups_(g[i])) continue;
      mv2 += s.mass(i) * v.col(Eigen::Index(i)).squaredNorm();
      n += D;
    }
    if (mv2 <= 0.0) return false;  // nothing moves: no direction to scale along
    const double f = std::sqrt(double(n) * kT_ / mv2);
    for (std::size_t i = 0; i < y.particles(); ++i) {
      if (groups_(g[i])) v.col(Eigen::Index(i)) *= f;
    }
    return true;
  }

 private:
  double kT_;
  GroupSelector groups_;
};

}  // namespace spam::md
