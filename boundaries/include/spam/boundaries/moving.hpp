#pragma once
// Particles moved as one rigid body by a prescribed law: a wave-maker's paddle, a piston, a
// stirrer. A constraint, like `fixed` and `driven`: it runs after every other term and sets the
// group's rates, dx/dt = u(x, t) and dv/dt = du/dt along the motion, whatever the rest of the
// model pushes with (the `load` diagnostic measures that push). Laws:
//   oscillation  u = A w cos(w t + phi) (every particle alike, A a D-vector, w = 2 pi / period),
//                so the body's displacement from its start is A (sin(w t + phi) - sin phi);
//   rotation     u = Omega x (x - c) about the centre c at the angular velocity Omega (a number
//                in 2D, a vector along the axis in 3D), a rigid turn whose positions the
//                integrator carries to its own order.
// The group's velocities start on the law (initialise), so that v = dx/dt throughout.
#include <cmath>
#include <numbers>

#include "spam/core/term.hpp"

namespace spam::boundaries {

template <int D>
class Moving final : public Term<D> {
 public:
  struct Oscillation {
    Vec<D> amplitude;
    double period, phase;
  };
  struct Rotation {
    Vec<D> centre;
    Eigen::Vector3d omega;  ///< along z in 2D
  };

  Moving(Oscillation o, GroupSelector groups) : oscillation_(o), groups_(std::move(groups)) {}
  Moving(Rotation r, GroupSelector groups) : rotation_(r), groups_(std::move(groups)) {}

  std::string_view name() const override { return "moving"; }
  // Nothing stored per particle: any order, any masses, any rezoning, any rank.
  TermTraits traits() const override { return {.changes_dxdt = true, .constraint = true, .unequal_masses = true, .distributed = true}; }

  // A ghost of the body (a particle of the rank above, core/domain.hpp) keeps dx/dt = v and no
  // acceleration, so that what goes back to its owner adds nothing to the law's rates there.
  void add_rates(const Context<D>& c, const State<D>& y, State<D>& dydt) const override {
    auto dx = dydt.x();
    auto dv = dydt.v();
    for (std::size_t i = 0; i < c.particles.size(); ++i) {
      if (!groups_(c.particles.group[i])) continue;
      const auto k = Eigen::Index(i);
      if (i >= c.owned_count()) {
        dx.col(k) = y.v().col(k);
        dv.col(k).setZero();
        continue;
      }
      const auto [u, a] = motion(c, y.x().col(k));
      dx.col(k) = u;
      dv.col(k) = a;
    }
  }
  std::optional<Vec<D>> prescribed_acceleration(const Context<D>& c, const State<D>& y, std::size_t i) const override {
    if (!groups_(c.particles.group[i])) return std::nullopt;
    return motion(c, y.x().col(Eigen::Index(i))).second;
  }
  void initialise(const Particles& p, State<D>& y) const override {
    for (std::size_t i = 0; i < p.size(); ++i)
      if (groups_(p.group[i])) y.v().col(Eigen::Index(i)) = motion(y.x().col(Eigen::Index(i)), 0.0).first;
  }

  /// The law's velocity and acceleration at position x and time t; `box`, where given, takes the
  /// nearest image of x - c on its periodic axes (a body across a periodic face, or a ghost's
  /// image of it under a decomposition, turns about the centre it is near).
  std::pair<Vec<D>, Vec<D>> motion(const Vec<D>& x, double t, const Box<D>* box = nullptr) const {
    if (oscillation_) {
      const double w = 2.0 * std::numbers::pi / oscillation_->period, s = w * t + oscillation_->phase;
      return {oscillation_->amplitude * (w * std::cos(s)), oscillation_->amplitude * (-w * w * std::sin(s))};
    }
    const auto& r = *rotation_;
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    d.head<D>() = box ? box->minimum_image(x - r.centre) : Vec<D>(x - r.centre);
    const Eigen::Vector3d u = r.omega.cross(d), a = r.omega.cross(u);
    return {u.head<D>(), a.head<D>()};
  }
  std::pair<Vec<D>, Vec<D>> motion(const Context<D>& c, const Vec<D>& x) const { return motion(x, c.time, &c.whole_box()); }

 private:
  std::optional<Oscillation> oscillation_;
  std::optional<Rotation> rotation_;
  GroupSelector groups_;
};

}  // namespace spam::boundaries
