#pragma once
// Kick-drift-kick leapfrog with predicted variables, for any model (velocity-dependent forces,
// extra variables, dx/dt other than v): one rate evaluation a step, global error O(dt^2). The
// scheme of SPH codes that step dissipative fluids this way (Springel, Mon. Not. R. Astron. Soc.
// 364, 1105 (2005), Sec. 4, Gadget-2's kick-drift-kick with predicted velocities; SWIFT's
// predicted hydro variables). Write y = (x, u), u the velocities and every extra variable, and
// f = (f_x, f_u) its rates; f^n is the rate at the end of the last step (first same as last):
//   half kick     u^{n+1/2} = u^n + dt/2 f_u^n
//   drift         x^{n+1}   = x^n + dt (v^{n+1/2} + c^n)
//   predict       u^*       = u^{n+1/2} + dt/2 f_u^n                   (u at n+1, to first order)
//   evaluate      f^{n+1}   = f(t + dt, x^{n+1}, u^*)
//   half kick     u^{n+1}   = u^{n+1/2} + dt/2 f_u^{n+1},
// c = f_x - v the part of dx/dt beyond the velocity at the evaluation (XSPH's; exactly 0 where
// dx/dt is v).
// Where the accelerations depend on positions alone and the state holds nothing else, u^* is
// never read and the scheme is velocity Verlet: symplectic and time-reversible. Otherwise the
// rates are taken at predicted values, which costs the time reversibility but not the order; a
// decay mode of rate lambda is stable for lambda dt <= 1 (RK4: 2.8), an oscillation of frequency
// omega for omega dt < 2 (RK4: 2.8), at a quarter of RK4's evaluations. A step operation that
// changes y costs one evaluation more (sync): f^n must be that of the state the step starts from.
#include <utility>

#include "spam/core/integrator.hpp"

namespace spam {

template <int D>
class Leapfrog final : public Integrator<D> {
 public:
  std::string_view name() const override { return "leapfrog"; }
  int evaluations_per_step() const override { return 1; }
  bool evaluates_at_end() const override { return true; }

  void start(System<D>& s, const State<D>& y, double t, double) override { evaluate(s, y, t); }

  void step(System<D>& s, State<D>& y, double t, double dt) override {
    if (!valid_ || !f_.same_shape(y)) evaluate(s, y, t);
    const std::size_t m = D * y.particles(), size = y.data().size();
    const double half = 0.5 * dt;
    if (!half_.same_shape(y)) half_ = y;
    double* const yd = y.data().data();
    double* const u = half_.data().data();  // u^{n+1/2}; its x part is not used
    const double* const f = f_.data().data();
    // The half kick, the drift (x^{n+1} into y) and the prediction (u^* into y), in one pass.
    parallel_for(size - m, [&](std::size_t k) {
      const std::size_t at = m + k;
      u[at] = yd[at] + half * f[at];
      if (k < m) yd[k] += dt * (u[at] + f[k]);  // k < m: u[at] is v^{n+1/2} of coordinate k, f[k] its c^n
      yd[at] = u[at] + half * f[at];
    });
    evaluate(s, y, t + dt);
    parallel_for(size - m, [&](std::size_t k) { yd[m + k] = u[m + k] + half * f[m + k]; });
  }

  void permute(std::span<const std::size_t> perm) override {
    if (valid_ && perm.size() == f_.particles()) {
      f_.permute(perm);
    } else {
      valid_ = false;  // a rezoning changed the particle count: the next sync evaluates
    }
  }
  std::vector<State<D>*> history(const State<D>& y) override {
    if (!valid_ || !f_.same_shape(y)) return {};
    return {&f_};
  }
  /// A step operation changed y: f^n is evaluated anew where the rates may have changed.
  void sync(System<D>& s, const State<D>& y, double t, bool rates_changed) override {
    if (rates_changed || !valid_ || !f_.same_shape(y)) evaluate(s, y, t);
  }

  void save(ArchiveWriter& w) const override {
    w.boolean(valid_);
    w.array(std::span<const double>(f_.data().data(), valid_ ? f_.data().size() : 0));
  }
  void load(ArchiveReader& r, const State<D>& y) override {
    valid_ = r.boolean("leapfrog rates valid");
    f_ = y;
    const std::vector<double> f = r.array<double>("leapfrog rates", valid_ ? y.data().size() : 0);
    std::copy(f.begin(), f.end(), f_.data().begin());
  }

 private:
  // f at (t, y), its x part then c = dx/dt - v.
  void evaluate(System<D>& s, const State<D>& y, double t) {
    if (!f_.same_shape(y)) f_ = y;
    s.rates(t, y, f_);
    const std::size_t m = D * y.particles();
    const double* const v = y.data().data() + m;
    double* const c = f_.data().data();
    parallel_for(m, [&](std::size_t k) { c[k] -= v[k]; });
    valid_ = true;
  }

  State<D> f_, half_;
  bool valid_ = false;
};

}  // namespace spam
