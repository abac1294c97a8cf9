#pragma once
// FIRE energy minimisation (Bitzek, Koskinen, Gaehler, Moseler & Gumbsch, Phys. Rev. Lett. 97,
// 170201 (2006)), in the FIRE 2.0 form of Guenole et al., Comput. Mater. Sci. 175, 109584
// (2020), which LAMMPS's `min_style fire` follows: a damped motion whose velocity is turned
// towards the force, with a step that grows while the power F . v stays positive and is cut,
// with the velocity zeroed and half a step taken back, when it turns negative. Each iteration:
//   P = F . v;
//   P > 0: after `delay` such iterations in a row, dt = min(1.1 dt, dt_max), alpha *= 0.99;
//   P <= 0: dt = max(dt / 2, dt_min) and alpha = alpha0 (not within the first `delay`
//           iterations), x -= dt v / 2, v = 0;
//   v += dt F / m;  v = (1 - alpha) v + alpha |v| F / |F|;  x += dt v;  F = F(x),
// with dt this iteration cut to dmax / |v| where a velocity component would carry a particle
// further than dmax (0.1, LAMMPS's default), so that an overlap's huge force cannot throw
// particles across the box.
// Norms are over the whole force and velocity vectors. Converged when |F| < ftol (LAMMPS's
// ftol: the length of the global force vector) or, with etol > 0, when the potential energy
// changed by less than etol times its mean magnitude over the last iteration (LAMMPS's etol,
// checked, as there, only `delay` iterations after the last reset).
// It starts from rest, whatever the velocities it is handed, as LAMMPS's minimize does. A
// minimisation stage's time is fictitious: each iteration counts the stage's dt.
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "spam/core/integrator.hpp"
#include "spam/core/parallel.hpp"

namespace spam {

struct FireSettings {
  double ftol = 1e-8;      ///< stop when |F| falls below this
  double etol = 0.0;       ///< and, if > 0, when the relative energy change falls below this
  double dt_max = 10.0;    ///< the largest step, in units of the stage's dt
  double dt_min = 0.02;    ///< the smallest, likewise
  int delay = 20;          ///< positive-power iterations before the step grows
  double alpha0 = 0.25;    ///< the mixing's start
  double grow = 1.1, shrink = 0.5, alpha_shrink = 0.99;
  double dmax = 0.1;       ///< no particle moves further in one iteration (LAMMPS's dmax)
};

template <int D>
class Fire final : public Integrator<D> {
 public:
  explicit Fire(FireSettings s = {}) : set_(s) {}
  std::string_view name() const override { return "fire"; }
  int evaluations_per_step() const override { return 1; }

  /// The first of `terms` whose forces do not derive from the potential energy alone (it depends
  /// on velocities, changes dx/dt or carries variables of its own), or null: FIRE minimises the
  /// potential energy of what acts in its stage.
  static const Term<D>* unfit(const std::vector<const Term<D>*>& terms) {
    for (const Term<D>* t : terms) {
      const TermTraits tr = t->traits();
      const StateLayout vars = t->variables();
      if (tr.velocity_dependent || tr.changes_dxdt || !vars.fields.empty() || !vars.globals.empty()) return t;
    }
    return nullptr;
  }

  void start(System<D>& s, const State<D>& y, double t, double dt) override {
    dt0_ = dt;
    dt_ = dt;
    taken_ = dt;
    alpha_ = set_.alpha0;
    positive_ = 0;
    iteration_ = 0;
    converged_ = false;
    a_ = y;
    evaluate(s, y, t);
    energy_ = set_.etol > 0.0 ? s.potential_energy(t, y) : 0.0;
    converged_ = force_norm_ < set_.ftol;
  }

  void step(System<D>& s, State<D>& y, double t, double) override {
    const std::size_t m = std::size_t(D) * y.particles();
    double* const x = y.data().data();
    double* const v = x + m;
    const double* const a = a_.data().data() + m;
    if (iteration_ == 0) parallel_for(m, [&](std::size_t c) { v[c] = 0.0; });  // from rest, as LAMMPS's minimize
    const auto dot = [&](auto&& f) { return total(s, y, f); };
    const double power = dot([&](std::size_t i) {
      double p = 0.0;
      for (int k = 0; k < D; ++k) p += s.mass(i) * a[D * i + std::size_t(k)] * v[D * i + std::size_t(k)];
      return p;
    });
    if (power > 0.0) {
      if (++positive_ > set_.delay) {
        dt_ = std::min(dt_ * set_.grow, set_.dt_max * dt0_);
        alpha_ *= set_.alpha_shrink;
      }
    } else {
      positive_ = 0;
      if (iteration_ >= std::uint64_t(set_.delay)) {
        dt_ = std::max(dt_ * set_.shrink, set_.dt_min * dt0_);
        alpha_ = set_.alpha0;
      }
      parallel_for(m, [&](std::size_t c) {
        x[c] -= 0.5 * taken_ * v[c];
        v[c] = 0.0;
      });
    }
    // The step this iteration takes: dt, or less where the kicked velocity would carry a
    // particle further than dmax along an axis (an overlap's force, thousands of times the usual,
    // would otherwise throw it across the box), as LAMMPS limits it.
    const double fastest = s.max_over_ranks(parallel_max(std::size_t(D) * s.owned(y), [&](std::size_t b, std::size_t e) {
      double q = 0.0;
      for (std::size_t c = b; c < e; ++c) q = std::max(q, std::abs(v[c] + dt_ * a[c]));
      return q;
    }));
    taken_ = fastest * dt_ > set_.dmax ? set_.dmax / fastest : dt_;
    parallel_for(m, [&](std::size_t c) { v[c] += taken_ * a[c]; });
    const double v_norm = std::sqrt(dot([&](std::size_t i) {
      double q = 0.0;
      for (int k = 0; k < D; ++k) q += v[D * i + std::size_t(k)] * v[D * i + std::size_t(k)];
      return q;
    }));
    const double mix = force_norm_ > 0.0 ? alpha_ * v_norm / force_norm_ : 0.0;
    parallel_for(m, [&](std::size_t c) {
      v[c] = (1.0 - alpha_) * v[c] + mix * s.mass(c / D) * a[c];
      x[c] += taken_ * v[c];
    });
    ++iteration_;
    evaluate(s, y, t + dt_);
    converged_ = force_norm_ < set_.ftol;
    if (set_.etol > 0.0) {
      const double e = s.potential_energy(t + dt_, y);
      // Only once `delay` iterations have passed since the last reset, as LAMMPS does: just
      // after one the velocity is zero and the energy barely moves.
      converged_ = converged_ || (positive_ > set_.delay && std::abs(e - energy_) < set_.etol * 0.5 * (std::abs(e) + std::abs(energy_) + 1e-300));
      energy_ = e;
    }
  }

  bool finished() const override { return converged_; }
  std::vector<std::pair<std::string, double>> results() const override {
    return {{"converged", converged_ ? 1.0 : 0.0}, {"iterations", double(iteration_)}, {"force_norm", force_norm_}};
  }

  void permute(std::span<const std::size_t> perm) override { a_.permute(perm); }
  std::vector<State<D>*> history(const State<D>& y) override {
    if (!a_.same_shape(y)) return {};
    return {&a_};
  }
  void sync(System<D>& s, const State<D>& y, double t, bool rates_changed) override {
    if (rates_changed) evaluate(s, y, t);
  }

  void save(ArchiveWriter& w) const override {
    w.array(a_.data());
    w.f64(dt0_);
    w.f64(dt_);
    w.f64(taken_);
    w.f64(alpha_);
    w.f64(energy_);
    w.f64(force_norm_);
    w.u64(std::uint64_t(positive_));
    w.u64(iteration_);
    w.boolean(converged_);
  }
  // (A minimisation whose stage has not begun has no forces yet: an empty array.)
  void load(ArchiveReader& r, const State<D>& y) override {
    const std::vector<double> a = r.array<double>("fire forces");
    if (!a.empty() && a.size() != y.data().size()) r.fail("fire forces: expected " + std::to_string(y.data().size()) + " values, found " + std::to_string(a.size()));
    a_ = a.empty() ? State<D>() : y;
    std::copy(a.begin(), a.end(), a_.data().begin());
    dt0_ = r.f64("fire dt0");
    dt_ = r.f64("fire dt");
    taken_ = r.f64("fire step taken");
    alpha_ = r.f64("fire alpha");
    energy_ = r.f64("fire energy");
    force_norm_ = r.f64("fire force norm");
    positive_ = int(r.u64("fire positive steps"));
    iteration_ = r.u64("fire iterations");
    converged_ = r.boolean("fire converged");
  }

 private:
  // The accelerations at y into a_, and |F|.
  void evaluate(System<D>& s, const State<D>& y, double t) {
    s.rates(t, y, a_);
    const std::size_t m = std::size_t(D) * y.particles();
    const double* const a = a_.data().data() + m;
    force_norm_ = std::sqrt(total(s, y, [&](std::size_t i) {
      double q = 0.0;
      for (int k = 0; k < D; ++k) q += std::pow(s.mass(i) * a[D * i + std::size_t(k)], 2);
      return q;
    }));
  }
  // The sum of f(i) over the particles, on every rank: this rank's own, then over the ranks
  // (under a decomposed domain the norms and the power are of the whole vectors).
  template <class F>
  static double total(const System<D>& s, const State<D>& y, F&& f) {
    double sum = parallel_sum(s.owned(y), [&](std::size_t b, std::size_t e) {
      double part = 0.0;
      for (std::size_t i = b; i < e; ++i) part += f(i);
      return part;
    });
    s.sum_over_ranks(std::span<double>(&sum, 1));
    return sum;
  }

  FireSettings set_;
  State<D> a_;  // the rates at y: its dv/dt part, times the masses, is the force
  double dt0_ = 0.0, dt_ = 0.0, taken_ = 0.0, alpha_ = 0.0, energy_ = 0.0, force_norm_ = 0.0;  // taken_: the last iteration's step
  int positive_ = 0;
  std::uint64_t iteration_ = 0;
  bool converged_ = false;
};

}  // namespace spam
