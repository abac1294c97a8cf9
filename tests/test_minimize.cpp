// FIRE minimisation stages (core/fire.hpp): they reach minima known exactly, stop where the
// force vanishes or at their iteration limit, and refuse what they cannot minimise.
#define BOOST_TEST_MODULE minimize
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "spam/app/case_loader.hpp"
#include "support.hpp"

using namespace spam;

namespace {

// The run.json entry of a stage's method.
double result(const Simulation<1>& s, std::size_t stage, const std::string& key) {
  for (const auto& [k, v] : s.stage_methods.at(stage)->results())
    if (k == key) return v;
  BOOST_FAIL("no result " << key);
  return 0.0;
}

// A chain of ten particles with springs (stiffness 1, rest length 1) whose first particle is
// fixed at x = 1, pulled along +x by gravity g: `max` iterations of FIRE to |F| < 1e-12.
Simulation<1> hanging_chain(double g, const std::string& max_time, const std::string& tolerances = "ftol = 1e-12") {
  return test::case_from_text<1>("hanging", R"(
[particles]
lattice = "chain"
count = 10
spacing = 1.0
[[terms]]
type = "harmonic_bonds"
[[terms]]
type = "fixed"
groups = "first"
[[terms]]
type = "gravity"
acceleration = [)" + std::to_string(g) + R"(]
[integrator]
type = "verlet"
dt = 0.1
[[stages]]
name = "relax"
duration = )" + max_time + R"(
thermo_interval = 10.0
minimize = { )" + tolerances + R"( }
)");
}

}  // namespace

// Bond j (between particles j and j + 1) carries the weight of the 10 - j particles below it:
// stretched by m g (10 - j) / k. FIRE reaches the exact positions to the force tolerance: a force
// 1e-12 leaves displacements of order 1e-12 / k times the chain's length (allowed 1e-9).
BOOST_AUTO_TEST_CASE(fire_finds_the_hanging_chain_exactly) {
  const double g = 0.05;
  Simulation<1> sim = hanging_chain(g, "1000.0");
  Observer<1> none;
  BOOST_REQUIRE(run(sim, none).exit == "completed");
  // The expected positions by rank along the chain (ids in chain order; the list may re-sort).
  std::vector<double> expected{1.0};
  for (std::size_t j = 1; j < 10; ++j) expected.push_back(expected.back() + 1.0 + g * double(10 - j));
  const auto& ids = sim.system.particles().id;
  const std::int64_t first = *std::min_element(ids.begin(), ids.end());
  double worst = 0.0;
  for (std::size_t k = 0; k < 10; ++k)
    worst = std::max(worst, std::abs(sim.state.x()(0, Eigen::Index(k)) - expected[std::size_t(ids[k] - first)]));
  BOOST_TEST_MESSAGE("largest error " << worst << " after " << result(sim, 0, "iterations") << " iterations, |F| "
                                      << result(sim, 0, "force_norm"));
  BOOST_TEST(worst < 1e-9);
  BOOST_TEST(result(sim, 0, "converged") == 1.0);
  BOOST_TEST(result(sim, 0, "force_norm") < 1e-12);
  BOOST_TEST(sim.step < 10000u);  // it ended where it converged, not at its limit
}

// At its iteration limit the stage ends unconverged, says so, and the run goes on.
BOOST_AUTO_TEST_CASE(an_unconverged_minimisation_ends_at_its_limit) {
  Simulation<1> sim = hanging_chain(0.05, "1.0");  // ten iterations
  Observer<1> none;
  BOOST_REQUIRE(run(sim, none).exit == "completed");
  BOOST_TEST(sim.step == 10u);
  BOOST_TEST(result(sim, 0, "converged") == 0.0);
  BOOST_TEST(result(sim, 0, "iterations") == 10.0);
}

// With etol the stage ends where an iteration changes the energy by less than etol of its size
// (LAMMPS's etol, checked only `delay` iterations after a reset), before the force is small:
// fewer iterations (234 against 627), and an energy error of the order of etol (etol = 1e-10:
// measured 8.4e-11 against the ftol = 1e-12 run's energy; allowed 1e-8). Checked at every
// iteration instead, it stopped just after a reset, where the energy stalls (before the step
// cap dmax: at 166 iterations, with an error of 4e-8).
BOOST_AUTO_TEST_CASE(the_energy_tolerance_ends_a_minimisation_sooner) {
  test::ThermoRows<1> by_force, by_energy;
  Simulation<1> f = hanging_chain(0.05, "1000.0"), e = hanging_chain(0.05, "1000.0", "ftol = 1e-300, etol = 1e-10");
  BOOST_REQUIRE(run(f, by_force).exit == "completed");
  BOOST_REQUIRE(run(e, by_energy).exit == "completed");
  const double ef = by_force.rows.back().potential, ee = by_energy.rows.back().potential;
  BOOST_TEST_MESSAGE("energy " << ee << " after " << result(e, 0, "iterations") << " iterations (etol) against " << ef << " after "
                               << result(f, 0, "iterations") << " (ftol): relative difference " << std::abs(ee / ef - 1));
  BOOST_TEST(result(e, 0, "converged") == 1.0);
  BOOST_TEST(result(e, 0, "iterations") < result(f, 0, "iterations"));
  BOOST_TEST(std::abs(ee - ef) < 1e-8 * std::abs(ef));
}

// A Lennard-Jones fcc crystal (256 atoms at rho = 1, cutoff 2.5 sigma: under some tension, zero
// pressure is near rho = 1.09, but a local minimum) shaken by 2 time units of motion at kT = 0.2,
// far below melting, and then minimised: it returns to the perfect lattice, the minimum of the
// wells its atoms stayed in, whose energy the run's first row holds. A force below 1e-10 leaves
// an energy error of order |F|^2 / k, far below the sum's round-off (1e-13 relative, allowed 1e-11).
BOOST_AUTO_TEST_CASE(fire_returns_a_shaken_crystal_to_its_lattice) {
  Simulation<3> sim = test::case_from_text<3>("crystal", R"(
[particles]
lattice = "fcc"
cells = [4, 4, 4]
density = 1.0
[box]
periodic = [true, true, true]
[[terms]]
type = "pair"
potential = "lennard_jones"
epsilon = 1.0
sigma = 1.0
cutoff = 2.5
[[initial]]
type = "maxwell"
temperature = 0.2
seed = 1
zero_momentum = true
[integrator]
type = "verlet"
dt = 0.005
[[stages]]
name = "shake"
duration = 2.0
thermo_interval = 2.0
[[stages]]
name = "relax"
duration = 50.0
thermo_interval = 50.0
minimize = { ftol = 1e-10 }
)");
  test::ThermoRows<3> rows;
  BOOST_REQUIRE(run(sim, rows).exit == "completed");
  const double lattice = rows.rows.front().potential, shaken = rows.rows.at(1).potential, relaxed = rows.rows.back().potential;
  double iterations = 0.0, converged = 0.0;
  for (const auto& [k, v] : sim.stage_methods.at(1)->results()) {
    if (k == "iterations") iterations = v;
    if (k == "converged") converged = v;
  }
  BOOST_TEST_MESSAGE("potential energy: lattice " << lattice << ", shaken " << shaken << ", relaxed " << relaxed << " after " << iterations
                                                  << " iterations");
  BOOST_TEST(shaken > lattice + 1.0);  // the shaking moved it well away
  BOOST_TEST(converged == 1.0);
  BOOST_TEST(std::abs(relaxed / lattice - 1.0) < 1e-11);
  BOOST_TEST(rows.rows.back().kinetic < 1e-12);
}

// Two Lennard-Jones atoms overlapping at r = 0.3 sigma: the repulsion (3e8 epsilon / sigma)
// would throw them tens of thousands of sigma apart in one iteration, beyond the cutoff, where
// the force is zero and the minimiser would call that converged. dmax (0.1) holds each
// iteration's drift, and they settle at the pair's minimum, r = 2^(1/6) sigma: to 1e-10 given
// ftol 1e-10 and the well's curvature 57 epsilon / sigma^2. Without the cap (dmax = 1e9) they
// end beyond the cutoff, as described.
BOOST_AUTO_TEST_CASE(an_overlap_is_relaxed_not_exploded) {
  const auto relaxed = [](const std::string& dmax) {
    Simulation<3> s = test::case_from_text<3>("overlap", R"(
[[particles]]
group = "pair"
spacing = 0.3
region = { type = "box", lo = [0.0, 0.0, 0.0], hi = [0.6, 0.3, 0.3] }
[box]
lo = [-50.0, -50.0, -50.0]
hi = [50.0, 50.0, 50.0]
[[terms]]
type = "pair"
potential = "lennard_jones"
[integrator]
type = "verlet"
dt = 0.005
[[stages]]
name = "relax"
duration = 10.0
thermo_interval = 10.0
minimize = { ftol = 1e-10, dmax = )" + dmax + R"( }
)");
    BOOST_REQUIRE(s.state.particles() == 2u);
    Observer<3> none;
    BOOST_REQUIRE(run(s, none).exit == "completed");
    return (s.state.x().col(0) - s.state.x().col(1)).norm();
  };
  const double capped = relaxed("0.1"), uncapped = relaxed("1e9");
  BOOST_TEST_MESSAGE("distance after minimising from 0.3: " << capped << " with dmax 0.1, " << uncapped << " without");
  BOOST_TEST(capped == std::pow(2.0, 1.0 / 6.0), boost::test_tools::tolerance(1e-10));
  BOOST_TEST(uncapped > 2.5);
}

// Forces that do not come from the potential energy alone, or step operations, cannot act in a
// minimize stage: refused with the stage's line. Limited to the other stages, they may.
BOOST_AUTO_TEST_CASE(a_minimize_stage_refuses_what_it_cannot_minimise) {
  const std::string chain = R"(
[particles]
lattice = "chain"
count = 4
spacing = 1.0
[[terms]]
type = "harmonic_bonds"
[integrator]
type = "rk4"
dt = 0.1
[[stages]]
name = "warm"
duration = 1.0
thermo_interval = 1.0
[[stages]]
name = "relax"
duration = 1.0
thermo_interval = 1.0
minimize = {}
)";
  const auto message = [&](const std::string& extra) {
    try {
      test::case_from_text<1>("refused", chain + extra);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string friction = message("[[terms]]\ntype = \"friction\"\ntau = 1.0\n");
  BOOST_TEST_MESSAGE(friction);
  BOOST_TEST(friction.find("refused.toml:22: stages[1].minimize") != std::string::npos);  // the `minimize` line
  BOOST_TEST(friction.find("term friction") != std::string::npos);
  const std::string rescale = message("[[operations]]\ntype = \"rescale\"\ntemperature = 1.0\n");
  BOOST_TEST(rescale.find("step operation rescale") != std::string::npos);
  BOOST_TEST(message("[[terms]]\ntype = \"friction\"\ntau = 1.0\nstages = \"warm\"\n").empty());
  BOOST_TEST(message("[[operations]]\ntype = \"rescale\"\ntemperature = 1.0\nstages = \"warm\"\n").empty());
}
