#pragma once
// A uniform gravitational field (Eq. 24b's -g; Sec. X's Phi_grav = sum m g y):
//   dv/dt += g (a D-vector, e.g. (0, -0.5)),  Phi = -sum_i m_i g . x_i.
#include "spam/core/term.hpp"

namespace spam::md {

template <int D>
class Gravity final : public Term<D> {
 public:
  explicit Gravity(Vec<D> g) : g_(g) {}
  std::string_view name() const override { return "gravity"; }
  TermTraits traits() const override { return {.conservative = true, .unequal_masses = true, .distributed = true}; }
  // (On a rank's own particles: a ghost's rates go back to its owner, which has its own.)
  void add_rates(const Context<D>& c, const State<D>&, State<D>& dydt) const override {
    dydt.v().leftCols(Eigen::Index(c.owned_count())).colwise() += g_;
  }
  Vec<D> field_acceleration() const override { return g_; }
  double potential_energy(const Context<D>& c, const State<D>& y) const override {
    const Eigen::Index n = Eigen::Index(c.owned_count());
    if (c.particles.mass.empty()) return -c.mass * (g_.transpose() * y.x().leftCols(n)).sum();
    double u = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) u -= c.particles.mass[std::size_t(i)] * g_.dot(y.x().col(i));
    return u;
  }

 private:
  Vec<D> g_;
};

}  // namespace spam::md
