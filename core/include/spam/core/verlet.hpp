#pragma once
// Velocity Verlet (Stoermer-Verlet): symplectic and time-reversible, one rate evaluation per step,
// global error O(dt^2). Only for Hamiltonian models: accelerations may depend on positions alone
// and the state may hold nothing but x and v.
#include <algorithm>
#include <stdexcept>
#include <string>

#include "spam/core/integrator.hpp"

namespace spam {

template <int D>
class VelocityVerlet final : public Integrator<D> {
 public:
  std::string_view name() const override { return "verlet"; }
  int evaluations_per_step() const override { return 1; }

  void check(const System<D>& s) const override {
    for (const auto& t : s.terms()) {
      const TermTraits tr = t->traits();
      const StateLayout vars = t->variables();
      if (tr.velocity_dependent || tr.changes_dxdt || !vars.fields.empty() || !vars.globals.empty()) {
        throw std::invalid_argument("integrator verlet needs a Hamiltonian model, but term " + std::string(t->name()) +
                                    " depends on velocities or carries extra variables; use rk4 or gear");
      }
    }
  }

  void start(System<D>& s, const State<D>& y, double t, double) override {
    a_ = y;
    s.rates(t, y, a_);
  }

  void step(System<D>& s, State<D>& y, double t, double dt) override {
    auto x = y.x();
    auto v = y.v();
    v += 0.5 * dt * a_.v();  // dv/dt part of the rates holds the accelerations
    x += dt * v;
    s.rates(t + dt, y, a_);
    v += 0.5 * dt * a_.v();
  }

  void permute(std::span<const std::size_t> perm) override { a_.permute(perm); }

  void sync(System<D>& s, const State<D>& y, double t, bool rates_changed) override {
    if (rates_changed) s.rates(t, y, a_);
  }

  void save(ArchiveWriter& w) const override { w.array(a_.data()); }
  void load(ArchiveReader& r, const State<D>& y) override {
    a_ = y;
    const std::vector<double> a = r.array<double>("verlet accelerations", y.data().size());
    std::copy(a.begin(), a.end(), a_.data().begin());
  }

 private:
  State<D> a_;  // rates at the current state: a_.v() are the accelerations
};

}  // namespace spam
