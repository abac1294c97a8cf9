#pragma once
// Gear's five-value predictor-corrector in Nordsieck form (C. W. Gear, "Numerical initial value
// problems in ordinary differential equations", 1971; coefficients as tabulated by Allen &
// Tildesley, "Computer simulation of liquids", App. E, and discussed by Berendsen & van Gunsteren,
// the paper's Ref. 25). One rate evaluation per step.
//
// Positions are integrated as second-order equations, x'' = a(x, v), with the scaled vector
//   r0 = x, r1 = dt x', r2 = dt^2/2 x'', r3 = dt^3/6 x''', r4 = dt^4/24 x'''';
// the extra ODE variables (fields, globals) as first-order equations, q' = g(q), with
//   q0 = q, q1 = dt q', q2 = dt^2/2 q'', q3 = dt^3/6 q''', q4 = dt^4/24 q''''.
// Predict with the Pascal-triangle Taylor step, evaluate the rates once at the prediction,
// correct every value by c_k times the mismatch in the equation of motion.
//
// The higher derivatives at a (re)start come from central differences of the rates along a short
// RK4 trajectory (t - 2dt ... t + 2dt), so that the method starts at its full order.
#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include "spam/core/integrator.hpp"
#include "spam/core/rk4.hpp"

namespace spam {

template <int D>
class Gear5 final : public Integrator<D> {
 public:
  /// Corrector coefficients for second-order equations (five values).
  static constexpr std::array<double, 5> c2{19.0 / 120.0, 3.0 / 4.0, 1.0, 1.0 / 2.0, 1.0 / 12.0};
  /// Corrector coefficients for first-order equations (five values).
  static constexpr std::array<double, 5> c1{251.0 / 720.0, 1.0, 11.0 / 12.0, 1.0 / 3.0, 1.0 / 24.0};

  std::string_view name() const override { return "gear"; }
  int evaluations_per_step() const override { return 1; }

  void check(const System<D>& s) const override {
    if (const Term<D>* t = s.term_changing_dxdt()) {
      throw std::invalid_argument("integrator gear integrates x'' = a, but term " + std::string(t->name()) +
                                  " changes dx/dt; use rk4");
    }
  }

  void start(System<D>& s, const State<D>& y, double t, double dt) override {
    dt_ = dt;
    f_ = y;
    // Rates at t + m dt, m = -2..2, along an RK4 trajectory through y.
    std::array<State<D>, 5> f;
    RungeKutta4<D> rk;
    for (int dir : {-1, 1}) {
      State<D> z = y;
      for (int m = 1; m <= 2; ++m) {
        rk.step(s, z, t + dir * (m - 1) * dt, dir * dt);
        f[std::size_t(2 + dir * m)] = y;
        s.rates(t + dir * m * dt, z, f[std::size_t(2 + dir * m)]);
      }
    }
    f[2] = y;
    s.rates(t, y, f[2]);
    const std::size_t nx = std::size_t(D) * y.particles();
    const std::size_t nq = y.extras().size();
    for (auto& r : r_) r.assign(nx, 0.0);
    for (auto& q : q_) q.assign(nq, 0.0);
    const auto X = [&](int m) { return std::span<const double>(f[std::size_t(m + 2)].data()).subspan(nx, nx); };
    const auto Q = [&](int m) { return std::span<const double>(f[std::size_t(m + 2)].extras()); };
    const double h = dt;
    // Fourth-order central differences for the first two derivatives, second order for the third.
    const auto d1 = [](double m2, double m1, double p1, double p2, double h1) { return (m2 - 8 * m1 + 8 * p1 - p2) / (12 * h1); };
    const auto d2 = [](double m2, double m1, double z, double p1, double p2, double h1) {
      return (-m2 + 16 * m1 - 30 * z + 16 * p1 - p2) / (12 * h1 * h1);
    };
    const auto d3 = [](double m2, double m1, double p1, double p2, double h1) { return (p2 - 2 * p1 + 2 * m1 - m2) / (2 * h1 * h1 * h1); };
    const auto yx = y.data().first(nx), yv = y.data().subspan(nx, nx);
    for (std::size_t k = 0; k < nx; ++k) {
      r_[0][k] = yx[k];
      r_[1][k] = h * yv[k];
      r_[2][k] = h * h / 2 * X(0)[k];
      r_[3][k] = h * h * h / 6 * d1(X(-2)[k], X(-1)[k], X(1)[k], X(2)[k], h);
      r_[4][k] = h * h * h * h / 24 * d2(X(-2)[k], X(-1)[k], X(0)[k], X(1)[k], X(2)[k], h);
    }
    const auto yq = y.extras();
    for (std::size_t k = 0; k < nq; ++k) {
      q_[0][k] = yq[k];
      q_[1][k] = h * Q(0)[k];
      q_[2][k] = h * h / 2 * d1(Q(-2)[k], Q(-1)[k], Q(1)[k], Q(2)[k], h);
      q_[3][k] = h * h * h / 6 * d2(Q(-2)[k], Q(-1)[k], Q(0)[k], Q(1)[k], Q(2)[k], h);
      q_[4][k] = h * h * h * h / 24 * d3(Q(-2)[k], Q(-1)[k], Q(1)[k], Q(2)[k], h);
    }
  }

  void step(System<D>& s, State<D>& y, double t, double dt) override {
    if (dt != dt_ || r_[0].size() != std::size_t(D) * y.particles()) start(s, y, t, dt);
    predict(r_);
    predict(q_);
    load(y);
    s.rates(t + dt, y, f_);
    const std::size_t nx = r_[0].size();
    const auto a = f_.data().subspan(nx, nx);
    for (std::size_t k = 0; k < nx; ++k) {
      const double miss = 0.5 * dt * dt * a[k] - r_[2][k];
      for (std::size_t m = 0; m < 5; ++m) r_[m][k] += c2[m] * miss;
    }
    const auto g = f_.extras();
    for (std::size_t k = 0; k < q_[0].size(); ++k) {
      const double miss = dt * g[k] - q_[1][k];
      for (std::size_t m = 0; m < 5; ++m) q_[m][k] += c1[m] * miss;
    }
    load(y);
  }

  void permute(std::span<const std::size_t> perm) override {
    const std::size_t n = perm.size();
    if (r_[0].size() != std::size_t(D) * n) return;  // not started: no history to reorder
    for (auto& r : r_) {
      const auto old = r;
      for (std::size_t k = 0; k < n; ++k)
        for (int a = 0; a < D; ++a) r[D * k + a] = old[D * perm[k] + a];
    }
    const std::size_t fields = n ? (q_[0].size() - n_globals()) / n : 0;
    for (auto& q : q_) {
      const auto old = q;
      for (std::size_t f = 0; f < fields; ++f)
        for (std::size_t k = 0; k < n; ++k) q[f * n + k] = old[f * n + perm[k]];
    }
  }

  /// Takes x, v and the extra variables from y (after a step operation); keeps the higher
  /// derivatives, as is usual for Gear methods with velocity rescaling or wall reflections.
  void sync(System<D>&, const State<D>& y, double, bool) override {
    const std::size_t nx = r_[0].size();
    if (nx != std::size_t(D) * y.particles()) return;  // not started
    const auto yd = y.data();
    for (std::size_t k = 0; k < nx; ++k) {
      r_[0][k] = yd[k];
      r_[1][k] = dt_ * yd[nx + k];
    }
    const auto yq = y.extras();
    for (std::size_t k = 0; k < q_[0].size(); ++k) q_[0][k] = yq[k];
  }

  void save(ArchiveWriter& w) const override {
    w.f64(dt_);
    for (const auto* set : {&r_, &q_})
      for (const auto& v : *set) w.array(v);
  }
  void load(ArchiveReader& r, const State<D>& y) override {
    dt_ = r.f64("gear dt");
    f_ = y;
    const std::size_t nx = std::size_t(D) * y.particles(), nq = y.extras().size();
    const bool started = !(r_[0] = r.array<double>("gear position history")).empty();
    // Not yet started: every array is empty; started: D N and (fields + globals) values each.
    if (started && r_[0].size() != nx) r.fail("gear position history: expected " + std::to_string(nx) + " values");
    for (std::size_t m = 1; m < 5; ++m) r_[m] = r.array<double>("gear position history", started ? nx : 0);
    for (auto& q : q_) q = r.array<double>("gear variable history", started ? nq : 0);
  }

 private:
  using Nordsieck = std::array<std::vector<double>, 5>;

  static void predict(Nordsieck& r) {
    for (std::size_t k = 0; k < r[0].size(); ++k) {
      r[0][k] += r[1][k] + r[2][k] + r[3][k] + r[4][k];
      r[1][k] += 2 * r[2][k] + 3 * r[3][k] + 4 * r[4][k];
      r[2][k] += 3 * r[3][k] + 6 * r[4][k];
      r[3][k] += 4 * r[4][k];
    }
  }

  void load(State<D>& y) const {
    const std::size_t nx = r_[0].size();
    auto yd = y.data();
    for (std::size_t k = 0; k < nx; ++k) {
      yd[k] = r_[0][k];
      yd[nx + k] = r_[1][k] / dt_;
    }
    auto yq = y.extras();
    for (std::size_t k = 0; k < yq.size(); ++k) yq[k] = q_[0][k];
  }

  std::size_t n_globals() const { return f_.globals().size(); }

  double dt_ = 0.0;
  Nordsieck r_, q_;
  State<D> f_;
};

}  // namespace spam
