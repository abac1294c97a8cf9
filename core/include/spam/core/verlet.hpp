#pragma once
// Velocity Verlet (Stoermer-Verlet): symplectic and time-reversible, one rate evaluation per step,
// global error O(dt^2). Only for Hamiltonian models: accelerations may depend on positions alone
// and the state may hold nothing but x and v.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "spam/core/integrator.hpp"
#include "spam/core/parallel.hpp"
#include "spam/core/simd.hpp"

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

  // Kick and drift in one pass over the particles, which also finds the longest drift (so that
  // the neighbour list's check is a bound, System::moved_at_most), the forces, the second kick.
  // The state is x then v (check() admits no other variables); a_'s dv/dt part holds the
  // accelerations.
  void step(System<D>& s, State<D>& y, double t, double dt) override {
    const std::size_t n = y.particles(), m = D * n;
    double* const x = y.data().data();
    double* const v = x + m;
    const double* const a = a_.data().data() + m;
    s.moved_at_most(kick_drift(x, v, a, n, dt));
    s.accelerations(t + dt, y, a_);
    const double h = 0.5 * dt;
    parallel_for(m, [&](std::size_t k) { v[k] += h * a[k]; });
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
  // v += dt/2 a, x += dt v for n particles; returns the longest drift |dt v| (a maximum: the
  // same for any thread count).
  static double kick_drift(double* __restrict x, double* __restrict v, const double* __restrict a, std::size_t n, double dt) {
    const double h = 0.5 * dt;
    const auto one = [=](std::size_t i) {
      double d2 = 0.0;
      for (int k = 0; k < D; ++k) {
        const std::size_t c = D * i + std::size_t(k);
        v[c] += h * a[c];
        const double dx = dt * v[c];
        x[c] += dx;
        d2 += dx * dx;
      }
      return d2;
    };
    return std::sqrt(parallel_max(n, [=](std::size_t begin, std::size_t end) {
      return simd::fastest([=] {
        if constexpr (D == 2) {  // four particles in two vectors
          return max_over_fours(begin, end, [=](std::size_t i, simd::Double4 (&dx)[2]) {
            for (std::size_t half = 0; half < 2; ++half) {
              const std::size_t c = 2 * i + 4 * half;
              simd::Double4 xc, vc, ac;
              std::memcpy(&xc, x + c, sizeof xc);
              std::memcpy(&vc, v + c, sizeof vc);
              std::memcpy(&ac, a + c, sizeof ac);
              vc += h * ac;
              dx[half] = dt * vc;
              xc += dx[half];
              std::memcpy(x + c, &xc, sizeof xc);
              std::memcpy(v + c, &vc, sizeof vc);
            }
          }, one);
        } else {
          return max_over(begin, end, one);
        }
      });
    }));
  }

  State<D> a_;  // rates at the current state: a_.v() are the accelerations
};

}  // namespace spam
