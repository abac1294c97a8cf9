#pragma once
// Classical fourth-order Runge-Kutta (the paper's default, Sec. I): four rate evaluations per
// step, local error O(dt^5), good for non-Hamiltonian (thermostated, dissipative) flows.
#include "spam/core/integrator.hpp"

namespace spam {

template <int D>
class RungeKutta4 final : public Integrator<D> {
 public:
  std::string_view name() const override { return "rk4"; }
  int evaluations_per_step() const override { return 4; }

  void step(System<D>& s, State<D>& y, double t, double dt) override {
    if (!k1_.same_shape(y)) k1_ = k2_ = k3_ = k4_ = tmp_ = y;
    s.rates(t, y, k1_);
    detail::axpy(tmp_.data(), y.data(), 0.5 * dt, k1_.data());
    s.rates(t + 0.5 * dt, tmp_, k2_);
    detail::axpy(tmp_.data(), y.data(), 0.5 * dt, k2_.data());
    s.rates(t + 0.5 * dt, tmp_, k3_);
    detail::axpy(tmp_.data(), y.data(), dt, k3_.data());
    s.rates(t + dt, tmp_, k4_);
    auto out = y.data();
    const auto a = k1_.data(), b = k2_.data(), c = k3_.data(), d = k4_.data();
    parallel_for(out.size(), [&](std::size_t k) { out[k] += dt / 6.0 * (a[k] + 2.0 * (b[k] + c[k]) + d[k]); });
  }

 private:
  State<D> k1_, k2_, k3_, k4_, tmp_;
};

}  // namespace spam
