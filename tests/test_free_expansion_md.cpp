// cases/free-expansion-md (Sec. V, Figs. 6-7) at reduced size (N = 1024): the Lucy gas expands
// into the empty squares; the co-moving entropy (Eq. 23) stays put during the adiabatic
// expansion while the laboratory-frame one rises at once, and it grows towards ln 4 once the flow
// thermalises. The grid fields conserve mass.
#define BOOST_TEST_MODULE free_expansion_md
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <numbers>
#include <iomanip>
#include <utility>

#include "spam/app/case_loader.hpp"
#include "spam/sph/grid.hpp"

using namespace spam;

namespace {

const std::vector<std::string> kReduced{"particles.columns=32", "particles.rows=32", "box.hi=[32.0, 32.0]", "fields.cells=[32,32]",
                                        "diagnostics.0.cells=[16,16]", "stages.0.duration=64", "stages.0.frame_interval=64"};

struct Rows : Observer<2> {
  void thermo(const ThermoRow& r) override { rows.push_back(r); }
  std::vector<ThermoRow> rows;
};

Simulation<2> reduced() {
  return app::build_simulation<2>(app::load_case(app::case_file(std::string(SPAM_SOURCE_DIR) + "/cases/free-expansion-md"), kReduced).root());
}

}  // namespace

BOOST_AUTO_TEST_CASE(entropy_of_the_free_expansion) {
  Simulation<2> sim = reduced();
  Rows r;
  BOOST_REQUIRE(run(sim, r).exit == "completed");
  // Columns: entropy_particle, entropy_cell, entropy_lab (changes since t = 0). Rows every 1.
  const ThermoRow& early = r.rows.at(4);
  BOOST_REQUIRE(early.time == 4.0);
  BOOST_TEST_MESSAGE("t = 4: particle " << early.extra[0] << ", cell " << early.extra[1] << ", lab " << early.extra[2]);
  // Adiabatic phase (before the gas meets its periodic images): the co-moving estimates move
  // little (e/n is constant along the adiabat P = rho^2/2; what rises comes from the smeared
  // rarefaction at the vacuum edge), while the laboratory frame counts the flow as heat and has
  // already gone most of the way (measured 0.23 and 0.07 against 1.02).
  BOOST_TEST(early.extra[2] > 0.5);
  BOOST_TEST(early.extra[0] < 0.3 * early.extra[2]);
  BOOST_TEST(early.extra[1] < 0.3 * early.extra[2]);
  // Late: thermalised, towards ln 4 = 1.386. At N = 1024 the edges of the initial square (a
  // quarter of the particles are within h of it) and the sound still ringing in the small cell
  // hold the average over t = 32 ... 64 at 1.22 (particles) and 1.08 (cells); the full-size run
  // comes closer (README). Once the flow is gone the laboratory frame agrees with the co-moving one.
  double late = 0.0, late_cell = 0.0, late_lab = 0.0;
  int count = 0;
  for (const auto& row : r.rows) {
    if (row.time < 32.0) continue;
    late += row.extra[0], late_cell += row.extra[1], late_lab += row.extra[2];
    ++count;
  }
  late /= count, late_cell /= count, late_lab /= count;
  BOOST_TEST_MESSAGE("late average: particle " << late << ", cell " << late_cell << ", lab " << late_lab << " (ln 4 = " << std::log(4.0) << ")");
  BOOST_TEST(late > 0.8 * std::log(4.0));
  BOOST_TEST(late < std::log(4.0) + 0.05);
  BOOST_TEST(late_cell > 0.7 * std::log(4.0));
  BOOST_TEST(late_lab == late, boost::test_tools::tolerance(0.1));
  // Energy: RK4 at dt = 0.05 with the smooth Lucy force (measured drift 1e-6).
  BOOST_TEST(r.rows.back().total() == r.rows.front().total(), boost::test_tools::tolerance(1e-5));
}

// Eq. 22 on a grid conserves mass: the sum of rho over a periodic grid times the cell area is
// N m, to the accuracy of the cell-centred quadrature of the smooth Lucy weight (1.6e-4 at
// h / spacing = 3, 2e-6 at 6, the grid used here: measured 2.3e-6); the momentum density sums to
// the total momentum likewise, to the same quadrature error of each particle's share (measured
// 2e-17 of the sum of |p_x|: the expansion is symmetric, and its total and the errors cancel).
// Allowed 1e-5 of each: 4x the mass's quadrature error, while a lost particle (1e-3) or a weight
// normalised 1e-4 off fails.
BOOST_AUTO_TEST_CASE(grid_interpolation_conserves_mass_and_momentum) {
  Simulation<2> sim = reduced();
  Observer<2> none;
  sim.stages[0].steps = 100;  // a few time units into the expansion: flowing, non-uniform
  BOOST_REQUIRE(run(sim, none).exit == "completed");
  const auto& box = sim.system.box();
  const auto g = sph::interpolate<2>(box, sph::grid_over<2>(box, {64, 64}), sph::Lucy<2>(3.0), 1.0, std::as_const(sim.state).x(), std::as_const(sim.state).v());
  const double area = g.grid.spacing[0] * g.grid.spacing[1];
  double mass = 0.0, px = 0.0;
  for (std::size_t c = 0; c < g.grid.points(); ++c) {
    mass += g.density[c] * area;
    px += g.momentum[2 * c] * area;
  }
  BOOST_TEST_MESSAGE("grid mass " << std::setprecision(12) << mass);
  BOOST_TEST(mass == 1024.0, boost::test_tools::tolerance(1e-5));
  const double total_px = sim.state.v().row(0).sum(), size = sim.state.v().row(0).cwiseAbs().sum();
  BOOST_TEST_MESSAGE("grid momentum " << px << " against " << total_px << ": " << std::abs(px - total_px) / size << " of sum |p_x|");
  BOOST_TEST(std::abs(px - total_px) < 1e-5 * size);
}

// The full-size scene (N = 16384, t = 64), late average over t = 32 ... 64 against ln 4:
// - entropy_lab counts every particle's kinetic energy as heat. Once the streams have mixed it
//   holds no bias but the remaining flow: the sound still ringing in the periodic cell, which
//   swings the entropy by +-3% between rows. Measured +1.2% over the window; allowed 2%.
// - entropy_particle subtracts the local flow, a kernel average over the neighbours, and with it
//   a share of the thermal motion: for independent velocities the weighted variance is short by
//   eps = sum_j w_j^2 / (sum_j w_j)^2 (the self term included), so that its thermal energy is
//   u + K (1 - eps) for u + K, u and K the potential and kinetic energies per particle. In a
//   uniform gas of number density n, eps = (w(0)^2 + n int w^2) / (w(0) + n)^2 = 0.0895 for
//   Lucy's h = 3 at n = 1: ln 4 + ln((u + K (1 - eps)) / (u + K)) = 1.317. Measured 1.329 (+0.9%,
//   the ringing again); allowed 2%.
// The approach with size: at N = 1024 the same window averages 1.22 (particles) and 1.28 (lab),
// the edges of the initial square (within h of a quarter of its particles) and the small cell's
// sound holding them back.
BOOST_AUTO_TEST_CASE(full_size_expansion_thermalises_to_ln_4, *boost::unit_test::label("long")) {
  Simulation<2> sim = app::build_simulation<2>(
      app::load_case(app::case_file(std::string(SPAM_SOURCE_DIR) + "/cases/free-expansion-md"),
                     {"stages.0.duration=64", "stages.0.frame_interval=64", "fields.cells=[16,16]"})
          .root());
  Rows r;
  BOOST_REQUIRE(run(sim, r).exit == "completed");
  const double n_particles = double(sim.state.particles()), area = 128.0 * 128.0, h = 3.0;
  double particle = 0.0, lab = 0.0, u = 0.0, kinetic = 0.0;
  int count = 0;
  for (const auto& row : r.rows) {
    if (row.time < 32.0) continue;
    particle += row.extra[0], lab += row.extra[2], u += row.potential, kinetic += row.kinetic;
    ++count;
  }
  particle /= count, lab /= count, u /= count * n_particles, kinetic /= count * n_particles;
  // int w^2 dA of Lucy's 2D weight w = 5 / (pi h^2) (1 + 3q)(1 - q)^3 by Simpson's rule in q.
  const double c = 5.0 / (std::numbers::pi * h * h);
  double integral = 0.0;
  const int steps = 2000;
  for (int k = 0; k <= steps; ++k) {
    const double q = double(k) / steps, f = std::pow(c * (1 + 3 * q) * std::pow(1 - q, 3), 2) * 2 * std::numbers::pi * q * h * h;
    integral += f * (k == 0 || k == steps ? 1.0 : (k % 2 ? 4.0 : 2.0)) / (3.0 * steps);
  }
  const double n = n_particles / area, eps = (c * c + n * integral) / std::pow(c + n, 2);
  const double expected = std::log(4.0) + std::log((u + kinetic * (1 - eps)) / (u + kinetic));
  BOOST_TEST_MESSAGE("t = 32 ... 64: u " << u << ", K " << kinetic << " per particle; eps " << eps << "; entropy_particle " << particle
                                         << " against " << expected << ", entropy_lab " << lab << " against ln 4");
  BOOST_TEST(particle == expected, boost::test_tools::tolerance(0.02));
  BOOST_TEST(lab == std::log(4.0), boost::test_tools::tolerance(0.02));
}
