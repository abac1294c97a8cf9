#pragma once
// Flat walls normal to a coordinate axis, at x_axis = position; "lower" keeps particles above the
// wall (x_axis > position), "upper" below it.
#include <cmath>

#include <fmt/format.h>

#include "spam/core/step_operation.hpp"
#include "spam/core/term.hpp"

namespace spam::boundaries {

enum class Side { lower, upper };

/// Penetration depth past the wall (positive inside the wall, else <= 0).
inline double depth(double x, double position, Side side) { return side == Side::lower ? position - x : x - position; }

/// The steep one-body repulsion of the paper's Eq. 25, Phi = k delta^4 for penetration delta > 0
/// (k = 50 in the paper): F = 4 k delta^3 out of the wall, grad^2 Phi = 12 k delta^2.
template <int D>
class WallPotential final : public Term<D> {
 public:
  /// A particle deeper than `max_depth` inside the wall has gone through it: the run stops.
  WallPotential(int axis, double position, Side side, double stiffness, double max_depth = 1.0)
      : axis_(axis), position_(position), side_(side), k_(stiffness), max_depth_(max_depth) {}
  std::string_view name() const override { return "wall"; }
  TermTraits traits() const override { return {.conservative = true, .unequal_masses = true, .distributed = true}; }

  // (Each sum over a rank's own particles, Context::owned: a ghost's rates go to its owner.)
  void add_rates(const Context<D>& c, const State<D>& y, State<D>& dydt) const override {
    const auto x = y.x();
    auto a = dydt.v();
    const double sign = side_ == Side::lower ? 1.0 : -1.0;
    for (Eigen::Index i = 0; i < Eigen::Index(c.owned_count()); ++i) {
      const double d = depth(x(axis_, i), position_, side_);
      if (d > 0.0) a(axis_, i) += sign * 4.0 * k_ * d * d * d / c.mass_of(std::size_t(i));
    }
  }
  double potential_energy(const Context<D>& c, const State<D>& y) const override {
    double u = 0.0;
    const auto x = y.x();
    for (Eigen::Index i = 0; i < Eigen::Index(c.owned_count()); ++i) {
      const double d = depth(x(axis_, i), position_, side_);
      if (d > 0.0) u += k_ * d * d * d * d;
    }
    return u;
  }
  void add_laplacian(const Context<D>& c, const State<D>& y, std::span<double> lap) const override {
    const auto x = y.x();
    for (Eigen::Index i = 0; i < Eigen::Index(c.owned_count()); ++i) {
      const double d = depth(x(axis_, i), position_, side_);
      if (d > 0.0) lap[std::size_t(i)] += 12.0 * k_ * d * d;
    }
  }
  std::optional<std::pair<std::size_t, std::string>> violation(const Context<D>& c, const State<D>& y) const override {
    const auto x = y.x();
    for (Eigen::Index i = 0; i < Eigen::Index(c.owned_count()); ++i) {
      const double d = depth(x(axis_, i), position_, side_);
      if (d > max_depth_) return std::pair{std::size_t(i), fmt::format("a particle is {:.3g} inside the wall at x_{} = {}, past its limit {}", d, axis_, position_, max_depth_)};
    }
    return {};
  }

 private:
  int axis_;
  double position_;
  Side side_;
  double k_, max_depth_;
};

/// A perfectly reflecting wall (Sec. III, Sec. X), a step operation: a particle found past the
/// wall at the end of a step is mirrored back, x -> 2 position - x, and its normal velocity
/// reversed, v -> -v. Energy is conserved; momentum normal to the wall is not.
template <int D>
class ReflectingWall final : public StepOperation<D> {
 public:
  ReflectingWall(int axis, double position, Side side) : axis_(axis), position_(position), side_(side) {}
  std::string_view name() const override { return "reflect"; }
  bool distributed() const override { return true; }

  // On a rank's own particles; whether any changed is the ranks' common answer (System::any).
  bool apply(System<D>& s, State<D>& y, double) override {
    auto x = y.x();
    auto v = y.v();
    bool changed = false;
    for (Eigen::Index i = 0; i < Eigen::Index(s.owned(y)); ++i) {
      if (depth(x(axis_, i), position_, side_) > 0.0) {
        x(axis_, i) = 2.0 * position_ - x(axis_, i);
        v(axis_, i) = -v(axis_, i);
        changed = true;
      }
    }
    return s.any(changed);
  }

 private:
  int axis_;
  double position_;
  Side side_;
};

/// Particles driven at a constant velocity u (the moving boundary x_1 = 1 + t of Sec. III): a
/// constraint setting dx/dt = u and dv/dt = 0 for the group; their velocity starts at u.
template <int D>
class Driven final : public Term<D> {
 public:
  Driven(Vec<D> velocity, GroupSelector groups) : u_(velocity), groups_(std::move(groups)) {}
  std::string_view name() const override { return "driven"; }
  // (A ghost's zero acceleration adds nothing to its owner's.)
  TermTraits traits() const override { return {.constraint = true, .unequal_masses = true, .distributed = true}; }
  void add_rates(const Context<D>& c, const State<D>&, State<D>& dydt) const override {
    auto dx = dydt.x();
    auto dv = dydt.v();
    for (std::size_t i = 0; i < c.particles.size(); ++i) {
      if (!groups_(c.particles.group[i])) continue;
      dx.col(Eigen::Index(i)) = u_;
      dv.col(Eigen::Index(i)).setZero();
    }
  }
  std::optional<Vec<D>> prescribed_acceleration(const Context<D>& c, const State<D>&, std::size_t i) const override {
    if (!groups_(c.particles.group[i])) return std::nullopt;
    return Vec<D>::Zero();
  }
  void initialise(const Particles& p, State<D>& y) const override {
    auto v = y.v();
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (groups_(p.group[i])) v.col(Eigen::Index(i)) = u_;
    }
  }

 private:
  Vec<D> u_;
  GroupSelector groups_;
};

}  // namespace spam::boundaries
