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
#include <algorithm>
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
    for (State<D>& h : history_) {
      h = y;
      std::fill(h.data().begin(), h.data().end(), 0.0);
    }
    const auto r_ = [&](std::size_t m) { return positions(m); };
    const auto q_ = [&](std::size_t m) { return variables(m); };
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
      r_(0)[k] = yx[k];
      r_(1)[k] = h * yv[k];
      r_(2)[k] = h * h / 2 * X(0)[k];
      r_(3)[k] = h * h * h / 6 * d1(X(-2)[k], X(-1)[k], X(1)[k], X(2)[k], h);
      r_(4)[k] = h * h * h * h / 24 * d2(X(-2)[k], X(-1)[k], X(0)[k], X(1)[k], X(2)[k], h);
    }
    const auto yq = y.extras();
    for (std::size_t k = 0; k < nq; ++k) {
      q_(0)[k] = yq[k];
      q_(1)[k] = h * Q(0)[k];
      q_(2)[k] = h * h / 2 * d1(Q(-2)[k], Q(-1)[k], Q(1)[k], Q(2)[k], h);
      q_(3)[k] = h * h * h / 6 * d2(Q(-2)[k], Q(-1)[k], Q(0)[k], Q(1)[k], Q(2)[k], h);
      q_(4)[k] = h * h * h * h / 24 * d3(Q(-2)[k], Q(-1)[k], Q(1)[k], Q(2)[k], h);
    }
  }

  void step(System<D>& s, State<D>& y, double t, double dt) override {
    if (dt != dt_ || !started(y)) start(s, y, t, dt);
    if (!f_.same_shape(y)) f_ = y;  // the particles changed ranks, their history with them
    predict(&Gear5::positions);
    predict(&Gear5::variables);
    load(y);
    s.rates(t + dt, y, f_);
    const std::size_t nx = std::size_t(D) * y.particles();
    const auto a = f_.data().subspan(nx, nx);
    for (std::size_t k = 0; k < nx; ++k) {
      const double miss = 0.5 * dt * dt * a[k] - positions(2)[k];
      for (std::size_t m = 0; m < 5; ++m) positions(m)[k] += c2[m] * miss;
    }
    const auto g = f_.extras();
    for (std::size_t k = 0; k < g.size(); ++k) {
      const double miss = dt * g[k] - variables(1)[k];
      for (std::size_t m = 0; m < 5; ++m) variables(m)[k] += c1[m] * miss;
    }
    load(y);
  }

  void permute(std::span<const std::size_t> perm) override {
    if (history_[0].particles() != perm.size()) return;  // not started: no history to reorder
    for (State<D>& h : history_) h.permute(perm);
  }
  /// The Nordsieck vectors, a state each (x holds r_m, the variables q_m; v is unused), which a
  /// decomposed domain migrates with the particles.
  std::vector<State<D>*> history(const State<D>& y) override {
    if (!started(y)) return {};
    std::vector<State<D>*> h;
    for (State<D>& m : history_) h.push_back(&m);
    return h;
  }

  /// Takes x, v and the extra variables from y (after a step operation); keeps the higher
  /// derivatives, as is usual for Gear methods with velocity rescaling or wall reflections.
  void sync(System<D>&, const State<D>& y, double, bool) override {
    if (!started(y)) return;
    const std::size_t nx = std::size_t(D) * y.particles();
    const auto yd = y.data();
    for (std::size_t k = 0; k < nx; ++k) {
      positions(0)[k] = yd[k];
      positions(1)[k] = dt_ * yd[nx + k];
    }
    const auto yq = y.extras();
    std::copy(yq.begin(), yq.end(), variables(0).begin());
  }

  void save(ArchiveWriter& w) const override {
    w.f64(dt_);
    const bool begun = !history_[0].data().empty();  // (started)
    for (std::size_t m = 0; m < 5; ++m) w.array(begun ? positions(m) : std::span<const double>{});
    for (std::size_t m = 0; m < 5; ++m) w.array(begun ? variables(m) : std::span<const double>{});
  }
  void load(ArchiveReader& r, const State<D>& y) override {
    dt_ = r.f64("gear dt");
    f_ = y;
    const std::size_t nx = std::size_t(D) * y.particles(), nq = y.extras().size();
    std::array<std::vector<double>, 5> x, q;
    x[0] = r.array<double>("gear position history");
    // Not yet started: every array is empty; started: D N and (fields + globals) values each.
    const bool begun = !x[0].empty();
    if (begun && x[0].size() != nx) r.fail("gear position history: expected " + std::to_string(nx) + " values");
    for (std::size_t m = 1; m < 5; ++m) x[m] = r.array<double>("gear position history", begun ? nx : 0);
    for (auto& v : q) v = r.array<double>("gear variable history", begun ? nq : 0);
    for (std::size_t m = 0; m < 5; ++m) {
      history_[m] = begun ? y : State<D>();
      if (!begun) continue;
      std::fill(history_[m].data().begin(), history_[m].data().end(), 0.0);
      std::copy(x[m].begin(), x[m].end(), positions(m).begin());
      std::copy(q[m].begin(), q[m].end(), variables(m).begin());
    }
  }

 private:
  // r_m (D values a particle) and q_m (the fields, then the globals) of the Nordsieck vectors.
  std::span<double> positions(std::size_t m) { return history_[m].data().first(std::size_t(D) * history_[m].particles()); }
  std::span<const double> positions(std::size_t m) const { return history_[m].data().first(std::size_t(D) * history_[m].particles()); }
  std::span<double> variables(std::size_t m) { return history_[m].extras(); }
  std::span<const double> variables(std::size_t m) const { return history_[m].extras(); }
  bool started(const State<D>& y) const { return history_[0].same_shape(y); }

  // The Pascal-triangle Taylor step of one set of Nordsieck vectors (positions or variables).
  void predict(std::span<double> (Gear5::*of)(std::size_t)) {
    const std::array<std::span<double>, 5> r{(this->*of)(0), (this->*of)(1), (this->*of)(2), (this->*of)(3), (this->*of)(4)};
    for (std::size_t k = 0; k < r[0].size(); ++k) {
      r[0][k] += r[1][k] + r[2][k] + r[3][k] + r[4][k];
      r[1][k] += 2 * r[2][k] + 3 * r[3][k] + 4 * r[4][k];
      r[2][k] += 3 * r[3][k] + 6 * r[4][k];
      r[3][k] += 4 * r[4][k];
    }
  }

  void load(State<D>& y) {
    const std::size_t nx = std::size_t(D) * y.particles();
    auto yd = y.data();
    for (std::size_t k = 0; k < nx; ++k) {
      yd[k] = positions(0)[k];
      yd[nx + k] = positions(1)[k] / dt_;
    }
    const auto q = variables(0);
    std::copy(q.begin(), q.end(), y.extras().begin());
  }

  double dt_ = 0.0;
  std::array<State<D>, 5> history_;  // the Nordsieck vectors m = 0..4, each of y's shape
  State<D> f_;
};

}  // namespace spam
