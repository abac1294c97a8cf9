#pragma once
// Rigid (fixed) particles: the time-independent rigid boundaries of the paper's Eq. 10,
// x_1 = 1, x_N = N, v_1 = v_N = 0. A constraint: it runs after every other term and zeroes the
// rates dx/dt and dv/dt of the selected particles, which therefore keep their initial positions
// and velocities. Their velocities are set when the state is built: zero, or a wall's sliding
// velocity (a cavity's lid, a belt): the particles stay where they are and carry that velocity,
// which wall particles hand to the liquid as their no-slip condition (sph/boundary.hpp).
#include "spam/core/term.hpp"

namespace spam::boundaries {

template <int D>
class Fixed final : public Term<D> {
 public:
  explicit Fixed(GroupSelector groups, Vec<D> velocity = Vec<D>::Zero()) : groups_(std::move(groups)), velocity_(velocity) {}

  std::string_view name() const override { return "fixed"; }
  TermTraits traits() const override { return {.constraint = true, .unequal_masses = true, .distributed = true}; }  // (a ghost held as its owner)

  void add_rates(const Context<D>& c, const State<D>&, State<D>& dydt) const override {
    auto dx = dydt.x();
    auto dv = dydt.v();
    for (std::size_t i = 0; i < c.particles.size(); ++i) {
      if (groups_(c.particles.group[i])) {
        dx.col(Eigen::Index(i)).setZero();
        dv.col(Eigen::Index(i)).setZero();
      }
    }
  }

  std::optional<Vec<D>> prescribed_acceleration(const Context<D>& c, const State<D>&, std::size_t i) const override {
    if (!groups_(c.particles.group[i])) return std::nullopt;
    return Vec<D>::Zero();
  }

  /// Sets the selected particles' velocities (zero, or the sliding velocity).
  void initialise(const Particles& p, State<D>& y) const override {
    auto v = y.v();
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (groups_(p.group[i])) v.col(Eigen::Index(i)) = velocity_;
    }
  }

 private:
  GroupSelector groups_;
  Vec<D> velocity_;
};

}  // namespace spam::boundaries
