// Thermostats and controls on named groups: friction (Eq. 24) against its exact decay,
// velocity rescaling (Eq. 28), the scaled Nose-Hoover form (Eq. 3) holding <m v^2> = D N kT
// within four standard errors (each under a third of 1%) with its extended energy conserved, the kinetic and
// configurational temperatures (Eqs. 4, 5) agreeing in equilibrium, and the Langevin
// thermostat's canonical energies.
#define BOOST_TEST_MODULE thermostats
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <numeric>
#include <random>

#include "spam/app/case_loader.hpp"
#include "spam/core/integrators.hpp"
#include "spam/core/run.hpp"
#include "spam/md/pair_force.hpp"
#include "spam/md/temperature.hpp"
#include "spam/md/thermostats.hpp"
#include "spam/md/velocity_rescale.hpp"
#include "support.hpp"

using namespace spam;

namespace {

Particles two_groups(std::size_t n) {
  Particles p;
  p.group_names = {"hot", "cold"};
  for (std::size_t i = 0; i < n; ++i) {
    p.id.push_back(std::int64_t(i));
    p.group.push_back(std::uint8_t(i % 2));
  }
  return p;
}

// A 2D fluid of Hoover's smooth potential (Eq. 27, smooth at its cutoff so that RK4 conserves
// energy to its order): 400 particles at density 0.8 in a periodic square, from a square lattice
// with random velocities.
Simulation<2> gas(std::unique_ptr<Integrator<2>> integrator) {
  const std::size_t side = 20, n = side * side;
  const double L = std::sqrt(double(n) / 0.8);
  Box<2> box;
  box.lo = Vec<2>::Zero();
  box.hi = Vec<2>::Constant(L);
  box.periodic = {true, true};
  Simulation<2> sim(System<2>(box, two_groups(n), 1.0, 0.3), std::move(integrator));
  sim.system.add(std::make_unique<md::PairForce<2, md::HooverPolynomial>>("hoover", md::HooverPolynomial{}));
  sim.state = State<2>(n, sim.system.layout());
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g;
  const double a = L / double(side);
  for (std::size_t k = 0; k < n; ++k) {
    sim.state.x().col(Eigen::Index(k)) = Vec<2>((double(k % side) + 0.5) * a, (double(k / side) + 0.5) * a);
    sim.state.v().col(Eigen::Index(k)) = Vec<2>(g(rng), g(rng));
  }
  return sim;
}

struct Rows : Observer<2> {
  void thermo(const ThermoRow& r) override { rows.push_back(r); }
  std::vector<ThermoRow> rows;
};

}  // namespace

// Friction alone: v(t) = v0 exp(-t / tau) exactly; RK4 at dt = 0.01 errs by ~(dt/tau)^5 t/dt.
BOOST_AUTO_TEST_CASE(friction_decays_velocities_exponentially) {
  Particles p = two_groups(2);
  System<1> s(Box<1>{}, p, 1.0, 0.3);
  s.add(std::make_unique<md::Friction<1>>(2.0, GroupSelector(p, std::vector<std::string>{"hot"})));
  State<1> y(2, s.layout());
  y.v()(0, 0) = 3.0;  // "hot": damped
  y.v()(0, 1) = 3.0;  // "cold": untouched
  RungeKutta4<1> rk;
  for (int k = 0; k < 500; ++k) rk.step(s, y, 0.01 * k, 0.01);
  BOOST_TEST(y.v()(0, 0) == 3.0 * std::exp(-5.0 / 2.0), boost::test_tools::tolerance(1e-10));
  BOOST_TEST(y.v()(0, 1) == 3.0);
  BOOST_TEST(y.x()(0, 0) == 3.0 * 2.0 * (1.0 - std::exp(-2.5)), boost::test_tools::tolerance(1e-10));
}

// Eq. 28: after the operation, sum m v^2 = D N kT for the group exactly; others untouched.
BOOST_AUTO_TEST_CASE(rescaling_sets_the_kinetic_temperature) {
  Simulation<2> sim = gas(std::make_unique<RungeKutta4<2>>());
  const Columns<2> before = sim.state.v();
  md::VelocityRescale<2> op(0.7, GroupSelector(sim.system.particles(), std::vector<std::string>{"cold"}));
  BOOST_TEST(op.apply(sim.system, sim.state, 0.0));
  double mv2 = 0.0;
  std::size_t n = 0;
  for (std::size_t k = 0; k < sim.state.particles(); ++k) {
    if (sim.system.particles().group[k] == 1) {
      mv2 += sim.state.v().col(Eigen::Index(k)).squaredNorm();
      ++n;
    } else {
      BOOST_TEST((sim.state.v().col(Eigen::Index(k)) - before.col(Eigen::Index(k))).norm() == 0.0);
    }
  }
  BOOST_TEST(mv2 / double(2 * n) == 0.7, boost::test_tools::tolerance(1e-14));
}

// Eq. 3 (scaled form) on half of the fluid at kT = 0.8, tau = 0.5: in a steady state
// <zeta'> = 0 gives <sum m v^2 / (n kT)> = 1 to within (zeta(t) - zeta(0)) tau^2 / t ~ 1e-3 over
// t = 200; thermo rows every 0.5 sample that average to about 1% (measured below 1%; tolerance
// 3%). The whole gas follows: the unthermostated half reaches the same temperature.
Simulation<2> thermostated_gas() {
  Simulation<2> sim = gas(std::make_unique<RungeKutta4<2>>());
  const GroupSelector hot(sim.system.particles(), std::vector<std::string>{"hot"});
  sim.system.add(std::make_unique<md::NoseHoover<2>>("zeta", 0.8, 0.5, md::Feedback::scaled, hot, md::count(sim.system.particles(), hot)));
  sim.state = State<2>(sim.state.particles(), sim.system.layout());  // now with zeta and s
  {
    Simulation<2> fresh = gas(std::make_unique<RungeKutta4<2>>());
    sim.state.x() = fresh.state.x();
    sim.state.v() = fresh.state.v();
  }
  sim.system.bind(sim.state);
  return sim;
}

using test::block_mean;

BOOST_AUTO_TEST_CASE(nose_hoover_holds_the_kinetic_temperature) {
  Simulation<2> sim = thermostated_gas();
  for (const std::string g : {"hot", "cold"})
    sim.diagnostics.push_back(std::make_unique<md::GroupTemperature<2>>(g, GroupSelector(sim.system.particles(), std::vector<std::string>{g})));
  sim.stages.push_back({"equilibrate", 0.005, 10000, 100, 0, {}});
  sim.stages.push_back({"measure", 0.005, 200000, 100, 0, {}});
  Rows r;
  BOOST_REQUIRE(run(sim, r).exit == "completed");
  std::vector<double> hot, cold, conf;
  for (const auto& row : r.rows) {
    if (row.time <= 50.0) continue;
    hot.push_back(row.extra[1]), conf.push_back(row.extra[2]), cold.push_back(row.extra[3]);
  }
  // Blocks of 20 rows (10 time units, ten thermostat times tau: independent means), four
  // standard errors; each error under a third of 1%, so that a temperature 1% off stands more
  // than three errors out (measured 0.11% and 0.18%).
  const auto [hot_t, hot_e] = block_mean(hot, 0, 20);
  const auto [cold_t, cold_e] = block_mean(cold, 0, 20);
  const auto [hot_conf, conf_e] = block_mean(conf, 0, 20);
  BOOST_TEST_MESSAGE("hot T_kinetic " << hot_t << " +- " << hot_e << ", T_configurational " << hot_conf << " +- " << conf_e
                                      << "; cold T_kinetic " << cold_t << " +- " << cold_e);
  for (const auto& [t, e] : {std::pair{hot_t, hot_e}, std::pair{cold_t, cold_e}}) {
    BOOST_TEST(std::abs(t - 0.8) < 4.0 * e);
    BOOST_TEST(3.0 * e < 0.01 * 0.8);
  }
  // Eq. 5: in equilibrium the configurational temperature equals the kinetic one; its estimator
  // F^2 / grad^2 Phi is noisier (a ratio of sums over 200 particles), so four of its standard
  // errors, whatever they are.
  BOOST_TEST(std::abs(hot_conf - 0.8) < 4.0 * conf_e);
}

// The extended energy E + n kT s + n kT tau^2 zeta^2 / 2 is a constant of the motion: what
// changes is RK4's error, which must fall at its order (32-fold per halving of dt; at least 16
// tested) -- a mistake in the reservoir's bookkeeping would not converge.
BOOST_AUTO_TEST_CASE(nose_hoover_extended_energy_is_conserved) {
  const auto drift = [](double dt) {
    Simulation<2> sim = thermostated_gas();
    const auto steps = std::uint64_t(std::lround(10.0 / dt));
    sim.stages.push_back({"run", dt, steps, steps / 20, 0, {}});
    Rows r;
    BOOST_REQUIRE(run(sim, r).exit == "completed");
    double worst = 0.0;
    for (const auto& row : r.rows) worst = std::max(worst, std::abs(row.extra[0] - r.rows.front().extra[0]));
    BOOST_REQUIRE(std::abs(r.rows.back().total() - r.rows.front().total()) > 100 * worst);  // E itself is not conserved
    return worst;
  };
  const double coarse = drift(0.005), fine = drift(0.0025);
  BOOST_TEST_MESSAGE("extended energy drift over t = 10: " << coarse << " (dt 0.005), " << fine << " (dt 0.0025)");
  BOOST_TEST(coarse / fine > 16.0);
}


// The Langevin thermostat (a step operation after velocity Verlet) on an Einstein crystal: 512
// harmonic wells (kappa = 1, omega = 1) in 3D at kT = 0.7, damping time 1. In the canonical
// state the kinetic and the potential energy are each (3/2) N kT. Over 400 time units (blocks of
// 10, ten damping times each), both within four standard errors (about 0.15% each) plus the
// scheme's configurational bias, of order (omega dt)^2 / 4 = 2.5e-5 at dt = 0.01. A thermostat
// 1% off, or one that holds the kinetic energy alone (rescaling would hold it exactly and let
// the wells be anything), fails.
BOOST_AUTO_TEST_CASE(langevin_samples_the_canonical_distribution) {
  const std::string text = R"(
[[particles]]
group = "atoms"
lattice = "cubic"
region = { type = "box", lo = [0.0, 0.0, 0.0], hi = [8.0, 8.0, 8.0] }
spacing = 1.0
[[terms]]
type = "tether"
stiffness = 1.0
power = 2
[[operations]]
type = "langevin"
temperature = 0.7
damping = 1.0
seed = 5
[integrator]
type = "verlet"
dt = 0.01
[[stages]]
name = "run"
duration = 420.0
thermo_interval = 0.5
)";
  Simulation<3> sim = test::case_from_text<3>("langevin", text);
  struct Rows final : Observer<3> {
    std::vector<double> kinetic, potential;
    void thermo(const ThermoRow& r) override {
      kinetic.push_back(r.kinetic);
      potential.push_back(r.potential);
    }
  } rows;
  BOOST_REQUIRE(run(sim, rows).exit == "completed");
  const double n = double(sim.state.particles()), expected = 1.5 * n * 0.7;
  BOOST_REQUIRE(n == 512.0);
  const std::size_t first = 40;  // 20 time units to forget the start at rest
  const auto [k, k_error] = block_mean(rows.kinetic, first, 20);
  const auto [u, u_error] = block_mean(rows.potential, first, 20);
  BOOST_TEST_MESSAGE("Langevin: K / (3/2 N kT) = " << k / expected << " +- " << k_error / expected << ", U / (3/2 N kT) = " << u / expected
                                                   << " +- " << u_error / expected);
  BOOST_TEST(std::abs(k - expected) < 4.0 * k_error + 2.5e-5 * expected);
  BOOST_TEST(std::abs(u - expected) < 4.0 * u_error + 2.5e-5 * expected);
  BOOST_TEST(k_error < 0.003 * expected);  // the test resolves a 1% error
}
