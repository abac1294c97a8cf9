// Integrators on the harmonic oscillator x'' = -x (exact: x = cos t), with a first-order rider
// z' = x (exact: z = sin t) so that Gear's first-order corrector is exercised too.
#define BOOST_TEST_MODULE integrators
#include <boost/test/unit_test.hpp>

#include <cmath>

#include "spam/core/integrators.hpp"

using namespace spam;

namespace {

class Oscillator final : public Term<1> {
 public:
  explicit Oscillator(bool rider) : rider_(rider) {}
  std::string_view name() const override { return "oscillator"; }
  StateLayout variables() const override { return rider_ ? StateLayout{{}, {"z"}} : StateLayout{}; }
  void add_rates(const Context<1>&, const State<1>& y, State<1>& dydt) const override {
    dydt.v()(0, 0) -= y.x()(0, 0);
    if (rider_) dydt.globals()[0] = y.x()(0, 0);
  }
  double potential_energy(const Context<1>&, const State<1>& y) const override { return 0.5 * y.x()(0, 0) * y.x()(0, 0); }

 private:
  bool rider_;
};

// Friction on the oscillator, x'' = -x - 2 gamma x' (exact: underdamped cosine), a
// velocity-dependent force.
class Damping final : public Term<1> {
 public:
  explicit Damping(double gamma) : gamma_(gamma) {}
  std::string_view name() const override { return "damping"; }
  TermTraits traits() const override {
    TermTraits t;
    t.velocity_dependent = true;
    t.conservative = false;
    return t;
  }
  void add_rates(const Context<1>&, const State<1>& y, State<1>& dydt) const override { dydt.v()(0, 0) -= 2 * gamma_ * y.v()(0, 0); }

 private:
  double gamma_;
};

System<1> oscillator_system(bool rider) {
  Particles p;
  p.id = {0};
  p.group = {0};
  p.group_names = {"all"};
  System<1> s(Box<1>{}, p, 1.0, 0.0);
  s.add(std::make_unique<Oscillator>(rider));
  return s;
}

// Error in (x, v, z) at t = T after integrating from x = 1, v = 0, z = 0.
double error_at(Integrator<1>& method, double dt, bool rider, double T = 10.0) {
  System<1> s = oscillator_system(rider);
  State<1> y(1, s.layout());
  y.x()(0, 0) = 1.0;
  method.start(s, y, 0.0, dt);
  const int n = int(std::lround(T / dt));
  for (int k = 0; k < n; ++k) method.step(s, y, k * dt, dt);
  double e = std::hypot(y.x()(0, 0) - std::cos(T), y.v()(0, 0) + std::sin(T));
  if (rider) e = std::hypot(e, y.globals()[0] - std::sin(T));
  return e;
}

// Observed order from halving dt twice: log2(e(dt) / e(dt/2)), averaged over two halvings.
double observed_order(Integrator<1>& method, double dt, bool rider) {
  const double e1 = error_at(method, dt, rider), e2 = error_at(method, dt / 2, rider), e3 = error_at(method, dt / 4, rider);
  BOOST_TEST_MESSAGE(method.name() << ": errors " << e1 << " " << e2 << " " << e3);
  return 0.5 * (std::log2(e1 / e2) + std::log2(e2 / e3));
}

// The damped oscillator from x = 1, v = 0 with gamma = 0.2: x = e^{-gamma t} (cos w t + gamma / w
// sin w t), w = sqrt(1 - gamma^2); the error in (x, v) at t = T = 10.
double damped_error_at(Integrator<1>& method, double dt) {
  const double gamma = 0.2, w = std::sqrt(1 - gamma * gamma), T = 10.0;
  System<1> s = oscillator_system(false);
  s.add(std::make_unique<Damping>(gamma));
  State<1> y(1, s.layout());
  y.x()(0, 0) = 1.0;
  method.start(s, y, 0.0, dt);
  const int n = int(std::lround(T / dt));
  for (int k = 0; k < n; ++k) method.step(s, y, k * dt, dt);
  const double e = std::exp(-gamma * T), x = e * (std::cos(w * T) + gamma / w * std::sin(w * T));
  const double v = -e * (1 + gamma * gamma / (w * w)) * w * std::sin(w * T);
  return std::hypot(y.x()(0, 0) - x, y.v()(0, 0) - v);
}

}  // namespace

// Classical RK4 is fourth order: the global error falls 16-fold per halving of dt. The tolerance
// 0.1 allows for the O(dt) correction to the asymptotic ratio at dt = 0.1 ... 0.025.
BOOST_AUTO_TEST_CASE(rk4_is_fourth_order) {
  RungeKutta4<1> rk;
  BOOST_TEST(observed_order(rk, 0.1, true) == 4.0, boost::test_tools::tolerance(0.1 / 4.0));
}

// Velocity Verlet is second order (Hairer, Lubich & Wanner, Geometric Numerical Integration).
BOOST_AUTO_TEST_CASE(verlet_is_second_order) {
  VelocityVerlet<1> vv;
  BOOST_TEST(observed_order(vv, 0.1, false) == 2.0, boost::test_tools::tolerance(0.05 / 2.0));
}

// Gear's five-value method is fourth order in phase space: the scaled velocity r1 = dt v carries
// a local error O(dt^5), so v is fourth order (on this linear problem x and the first-order rider
// z even converge at fifth order). At dt = 0.0125 ... 0.003125 those fifth-order parts still add
// about 5% to the norm at the largest dt, which lifts the measured order to about 4.1: hence the
// tolerance 0.15 (a third-order or fifth-order method would miss it by far).
BOOST_AUTO_TEST_CASE(gear_is_fourth_order) {
  Gear5<1> g;
  BOOST_TEST(observed_order(g, 0.0125, true) == 4.0, boost::test_tools::tolerance(0.15 / 4.0));
}

// The leapfrog with predicted variables (leapfrog.hpp) is second order on the oscillator with its
// first-order rider z' = x (an extra variable, kicked like v) and on the damped oscillator (a
// velocity-dependent force, taken at the predicted velocity): the error falls fourfold per
// halving of dt, within 0.1 of order 2 at dt = 0.1 ... 0.025 (a first-order prediction error
// leaking into the result would show as order 1).
BOOST_AUTO_TEST_CASE(leapfrog_is_second_order) {
  Leapfrog<1> lf;
  BOOST_TEST(observed_order(lf, 0.1, true) == 2.0, boost::test_tools::tolerance(0.05));
  const double e1 = damped_error_at(lf, 0.1), e2 = damped_error_at(lf, 0.05), e3 = damped_error_at(lf, 0.025);
  BOOST_TEST_MESSAGE("leapfrog, damped: errors " << e1 << " " << e2 << " " << e3);
  BOOST_TEST(0.5 * (std::log2(e1 / e2) + std::log2(e2 / e3)) == 2.0, boost::test_tools::tolerance(0.05));
}

// On a Hamiltonian model the leapfrog is velocity Verlet: the same trajectory to round-off (the
// two sum x + dt (v + dt/2 a) in another order), 1000 steps.
BOOST_AUTO_TEST_CASE(leapfrog_is_verlet_on_a_hamiltonian_model) {
  System<1> s = oscillator_system(false), s2 = oscillator_system(false);
  State<1> y(1, s.layout());
  y.x()(0, 0) = 0.3;
  y.v()(0, 0) = -0.7;
  State<1> y2 = y;
  Leapfrog<1> lf;
  VelocityVerlet<1> vv;
  const double dt = 0.1;
  lf.start(s, y, 0.0, dt);
  vv.start(s2, y2, 0.0, dt);
  for (int k = 0; k < 1000; ++k) {
    lf.step(s, y, k * dt, dt);
    vv.step(s2, y2, k * dt, dt);
  }
  BOOST_TEST(std::abs(y.x()(0, 0) - y2.x()(0, 0)) < 1e-12);
  BOOST_TEST(std::abs(y.v()(0, 0) - y2.v()(0, 0)) < 1e-12);
}

// Time reversibility of Verlet (CabanaMD tstIntegrator): forward n steps, flip v, n steps back,
// flip v: the start is recovered to round-off (a few ulps per step).
BOOST_AUTO_TEST_CASE(verlet_is_time_reversible) {
  System<1> s = oscillator_system(false);
  State<1> y(1, s.layout());
  y.x()(0, 0) = 0.3;
  y.v()(0, 0) = -0.7;
  const State<1> start = y;
  VelocityVerlet<1> vv;
  const double dt = 0.05;
  const int n = 1000;
  vv.start(s, y, 0.0, dt);
  for (int k = 0; k < n; ++k) vv.step(s, y, k * dt, dt);
  BOOST_TEST(std::abs(y.x()(0, 0) - start.x()(0, 0)) > 0.01);  // it did move
  y.v() *= -1.0;
  vv.start(s, y, 0.0, dt);
  for (int k = 0; k < n; ++k) vv.step(s, y, k * dt, dt);
  y.v() *= -1.0;
  BOOST_TEST(std::abs(y.x()(0, 0) - start.x()(0, 0)) < 1e-12);
  BOOST_TEST(std::abs(y.v()(0, 0) - start.v()(0, 0)) < 1e-12);
}

// RK4 is not reversible: the same round trip misses the start by far more than round-off.
// This shows that the reversibility test above can fail.
BOOST_AUTO_TEST_CASE(rk4_is_not_time_reversible) {
  System<1> s = oscillator_system(false);
  State<1> y(1, s.layout());
  y.x()(0, 0) = 0.3;
  y.v()(0, 0) = -0.7;
  RungeKutta4<1> rk;
  const double dt = 0.2;
  for (int k = 0; k < 1000; ++k) rk.step(s, y, k * dt, dt);
  y.v() *= -1.0;
  for (int k = 0; k < 1000; ++k) rk.step(s, y, k * dt, dt);
  BOOST_TEST(std::abs(y.x()(0, 0) - 0.3) > 1e-8);
}

// Verlet refuses velocity-dependent models; Gear refuses models whose dx/dt is not v, naming
// the term, and takes those whose dx/dt is v.
BOOST_AUTO_TEST_CASE(integrators_refuse_models_they_cannot_integrate) {
  System<1> s = oscillator_system(true);  // carries the extra variable z
  VelocityVerlet<1> vv;
  BOOST_CHECK_THROW(vv.check(s), std::invalid_argument);
  Gear5<1> g;
  BOOST_CHECK_NO_THROW(g.check(s));
  // A drift dx/dt += u (as XSPH or a prescribed motion adds).
  struct Drift final : Term<1> {
    std::string_view name() const override { return "drift"; }
    TermTraits traits() const override { return {.changes_dxdt = true}; }
    void add_rates(const Context<1>&, const State<1>&, State<1>& dydt) const override { dydt.x().array() += 0.5; }
  };
  s.add(std::make_unique<Drift>());
  try {
    g.check(s);
    BOOST_FAIL("gear took a model whose dx/dt is not v");
  } catch (const std::invalid_argument& e) {
    BOOST_TEST(std::string(e.what()).find("term drift changes dx/dt") != std::string::npos, e.what());
  }
  BOOST_CHECK_THROW(vv.check(s), std::invalid_argument);
  Leapfrog<1> lf;
  BOOST_CHECK_NO_THROW(lf.check(s));  // the leapfrog carries dx/dt - v itself
}
