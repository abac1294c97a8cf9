// The MD measurements of structure and transport: the radial distribution function (`rdf`,
// md/structure.hpp) against a lattice's shells and, on a Lennard-Jones fluid, against the
// energy and the virial of the same configurations; the mean squared displacement and the
// velocity autocorrelation (`diffusion`, md/diffusion.hpp) against free flight through a
// periodic box and the exact motion of an Einstein crystal.
#define BOOST_TEST_MODULE structure
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "spam/app/case_loader.hpp"
#include "support.hpp"

using namespace spam;

namespace {

template <int D>
Simulation<D> build(const std::string& body) {
  return test::case_from_text<D>("structure", body);
}

template <int D>
using Rows = test::ThermoRows<D>;

// An Einstein crystal of 64 harmonic wells (kappa = 4, omega = 2) from its sites with Maxwell
// velocities at kT = 0.5, Verlet at dt = 0.002 for 5 time units, with a `diffusion` diagnostic
// and its extra keys.
std::string einstein_crystal(const std::string& diffusion_keys) {
  return R"(
[particles]
group = "atoms"
lattice = "cubic"
region = { type = "box", lo = [0.0, 0.0, 0.0], hi = [4.0, 4.0, 4.0] }
spacing = 1.0
[[terms]]
type = "tether"
stiffness = 4.0
power = 2
[[initial]]
type = "maxwell"
temperature = 0.5
[[diagnostics]]
type = "diffusion"
)" + diffusion_keys + R"(
[integrator]
type = "verlet"
dt = 0.002
[[stages]]
name = "run"
duration = 5.0
thermo_interval = 0.1
)";
}

// The table a diagnostic writes to `file`.
template <int D>
Table table(const Simulation<D>& sim, const std::string& file) {
  for (const auto& d : sim.diagnostics)
    for (Table& t : d->tables())
      if (t.file == file) return t;
  BOOST_FAIL("no table " + file);
  return {};
}

}  // namespace

// A perfect fcc lattice at rest (Lennard-Jones forces cancel by symmetry): the coordination
// number counts the shells exactly, 12 at a / sqrt 2, 6 more at a, 24 at a sqrt(3/2) and 12 at
// a sqrt 2 (a the cubic cell, 1.587 at density 1), and g is zero between them.
BOOST_AUTO_TEST_CASE(the_rdf_counts_the_shells_of_a_lattice) {
  Simulation<3> sim = build<3>(R"(
[particles]
lattice = "fcc"
cells = [5, 5, 5]
density = 1.0
[box]
periodic = [true, true, true]
[[terms]]
type = "pair"
potential = "lennard_jones"
cutoff = 2.5
[[diagnostics]]
type = "rdf"
r_max = 2.4
bins = 240
every = 1
[integrator]
type = "verlet"
dt = 0.001
[[stages]]
name = "run"
duration = 0.003
thermo_interval = 0.003
)");
  Observer<3> quiet;
  BOOST_REQUIRE(run(sim, quiet).exit == "completed");
  const Table t = table(sim, "rdf.csv");
  BOOST_REQUIRE(t.rows.size() == 240);
  const double a = std::cbrt(4.0);
  // Coordination at a radius between shells (the bin whose outer edge is r).
  const auto n = [&](double r) { return t.rows[std::size_t(std::lround(r / 0.01)) - 1][2]; };
  BOOST_TEST(n(0.9 * a / std::sqrt(2.0)) == 0.0);
  BOOST_TEST(n(0.5 * (a / std::sqrt(2.0) + a)) == 12.0, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(n(0.5 * (a + a * std::sqrt(1.5))) == 18.0, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(n(0.5 * (a * std::sqrt(1.5) + a * std::sqrt(2.0))) == 42.0, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(n(2.4) == 54.0, boost::test_tools::tolerance(1e-12));
  // The first shell's bin (r = 1.1225 in [1.12, 1.13)): 12 neighbours over what an ideal gas of
  // N - 1 partners in the volume N puts into the bin's shell.
  const std::size_t k = std::size_t(a / std::sqrt(2.0) / 0.01);
  const double r1 = 0.01 * double(k), r2 = r1 + 0.01, N = 500.0;
  BOOST_TEST(t.rows[k][1] == 12.0 * N / ((N - 1.0) * 4.0 / 3.0 * std::numbers::pi * (r2 * r2 * r2 - r1 * r1 * r1)),
             boost::test_tools::tolerance(1e-9));
}

// The Lennard-Jones fluid (500 atoms, kT about 2, rho = 0.8, cut and shifted at 2.5): sampled
// at the thermo rows' steps, the rdf holds the same configurations as the energy and pressure
// columns, so that
//   U = (1/2) N (N - 1) / V  sum_k g_k shell_k phi(r_k),
//   W = P - 2K / (3V) = N (N - 1) / (6 V^2)  sum_k g_k shell_k r_k f(r_k)   (f = -phi'),
// the energy and virial routes, hold but for the histogram's quadrature: each pair's phi taken
// at its bin's centre, an error of order dr^2. Two histograms (dr = 0.01, 0.005) show it: the
// finer is within 0.1% and its error at most a third of the coarser's (a quarter for dr^2).
BOOST_AUTO_TEST_CASE(the_rdf_gives_the_energy_and_the_virial_of_its_configurations) {
  Simulation<3> sim = build<3>(R"(
[particles]
lattice = "fcc"
cells = [5, 5, 5]
density = 0.8
[box]
periodic = [true, true, true]
[[terms]]
type = "pair"
potential = "lennard_jones"
cutoff = 2.5
[[initial]]
type = "maxwell"
temperature = 3.0
zero_momentum = true
[[diagnostics]]
type = "pressure"
[[diagnostics]]
type = "rdf"
r_max = 2.5
bins = 250
every = 10
file = "coarse.csv"
[[diagnostics]]
type = "rdf"
r_max = 2.5
bins = 500
every = 10
file = "fine.csv"
[integrator]
type = "verlet"
dt = 0.005
[[stages]]
name = "run"
duration = 10.0
thermo_interval = 0.05
)");
  Rows<3> rows;
  BOOST_REQUIRE(run(sim, rows).exit == "completed");
  const double n = double(sim.state.particles()), V = sim.system.box().length().prod();
  double u = 0.0, w = 0.0;
  for (std::size_t r = 1; r < rows.rows.size(); ++r) {  // row 0 is the start, before any sample
    u += rows.rows[r].potential;
    w += rows.at(r, "pressure") - 2.0 * rows.rows[r].kinetic / (3.0 * V);
  }
  const double samples = double(rows.rows.size() - 1);
  u /= samples;
  w /= samples;
  const auto phi = [](double r) {  // shifted to zero at the cutoff, as the pair term's energy
    const auto lj = [](double s) { return 4.0 * (std::pow(s, -12) - std::pow(s, -6)); };
    return lj(r) - lj(2.5);
  };
  const auto f = [](double r) { return 24.0 * (2.0 * std::pow(r, -13) - std::pow(r, -7)); };
  double err[2][2];
  int k = 0;
  for (const char* file : {"coarse.csv", "fine.csv"}) {
    const Table t = table(sim, file);
    const double dr = 2.5 / double(t.rows.size());
    double su = 0.0, sw = 0.0;
    for (const auto& row : t.rows) {
      const double r = row[0], r1 = r - 0.5 * dr, r2 = r + 0.5 * dr;
      const double shell = 4.0 / 3.0 * std::numbers::pi * (r2 * r2 * r2 - r1 * r1 * r1);
      su += row[1] * shell * phi(r);
      sw += row[1] * shell * r * f(r);
    }
    const double u_rdf = 0.5 * n * (n - 1.0) / V * su, w_rdf = n * (n - 1.0) / (6.0 * V * V) * sw;
    err[k][0] = u_rdf / u - 1.0;
    err[k][1] = w_rdf / w - 1.0;
    BOOST_TEST_MESSAGE(fmt::format("dr = {}: U {:.5f} (rdf {:.5f}, {:+.2e}), W {:.5f} (rdf {:.5f}, {:+.2e})", dr, u, u_rdf, err[k][0], w,
                                   w_rdf, err[k][1]));
    ++k;
  }
  for (int q = 0; q < 2; ++q) {
    BOOST_TEST(std::abs(err[1][q]) < 1e-3);
    BOOST_TEST(std::abs(err[1][q]) < std::abs(err[0][q]) / 3.0);
  }
}

// Particles in parallel flight (one velocity, no relative motion, out of each other's range)
// through a periodic box, crossing it several times: the displacement is unwrapped across the
// faces, so msd = |v|^2 t^2, vacf = |v|^2 and D_GK(t) = |v|^2 t / 3, to round-off.
BOOST_AUTO_TEST_CASE(free_flight_is_unwrapped_across_the_box) {
  Simulation<3> sim = build<3>(R"(
[particles]
group = "atoms"
lattice = "cubic"
region = { type = "box", lo = [0.0, 0.0, 0.0], hi = [8.0, 8.0, 8.0] }
spacing = 2.0
[box]
periodic = [true, true, true]
lo = [0.0, 0.0, 0.0]
hi = [8.0, 8.0, 8.0]
[[terms]]
type = "pair"
potential = "lennard_jones"
cutoff = 1.0
[[initial]]
type = "velocity"
value = [1.3, -0.7, 0.2]
[[diagnostics]]
type = "diffusion"
[integrator]
type = "verlet"
dt = 0.01
[[stages]]
name = "run"
duration = 20.0
thermo_interval = 1.0
)");
  Rows<3> rows;
  BOOST_REQUIRE(run(sim, rows).exit == "completed");
  const double v2 = 1.3 * 1.3 + 0.7 * 0.7 + 0.2 * 0.2;
  for (std::size_t r = 0; r < rows.rows.size(); ++r) {
    const double t = rows.rows[r].time;
    BOOST_TEST(rows.at(r, "msd_all") == v2 * t * t, boost::test_tools::tolerance(1e-10));
    BOOST_TEST(rows.at(r, "msd_x_all") == 1.3 * 1.3 * t * t, boost::test_tools::tolerance(1e-10));
    BOOST_TEST(rows.at(r, "vacf_all") == v2, boost::test_tools::tolerance(1e-12));
    BOOST_TEST(rows.at(r, "diffusion_gk_all") == v2 * t / 3.0, boost::test_tools::tolerance(1e-10));
  }
  // 26 time units of travel along x through a box of 8: wrapped more than three times.
  BOOST_TEST(1.3 * 20.0 > 3.0 * 8.0);
}

// An Einstein crystal (harmonic tethers, kappa = 4, omega = 2) started at its sites with
// Maxwell velocities: x_i - s_i = v_i(0) sin(omega t) / omega exactly, so msd = <v0^2>
// sin^2(omega t) / omega^2, vacf = <v0^2> cos(omega t), D_GK = <v0^2> sin(omega t) / (3
// omega). Verlet at omega dt = 0.004: its phase error (omega dt)^2 omega t / 24 is below 1e-5
// over the run; the tolerance 1e-4 of <v0^2> (of <v0^2> / omega^2 for the msd).
BOOST_AUTO_TEST_CASE(an_einstein_crystal_follows_its_exact_motion) {
  Simulation<3> sim = build<3>(einstein_crystal(""));
  const double v02 = sim.state.v().squaredNorm() / double(sim.state.particles()), w = 2.0;
  Rows<3> rows;
  BOOST_REQUIRE(run(sim, rows).exit == "completed");
  double worst[3] = {0, 0, 0};
  for (std::size_t r = 0; r < rows.rows.size(); ++r) {
    const double t = rows.rows[r].time, s = std::sin(w * t);
    worst[0] = std::max(worst[0], std::abs(rows.at(r, "msd_all") - v02 * s * s / (w * w)) / (v02 / (w * w)));
    worst[1] = std::max(worst[1], std::abs(rows.at(r, "vacf_all") - v02 * std::cos(w * t)) / v02);
    worst[2] = std::max(worst[2], std::abs(rows.at(r, "diffusion_gk_all") - v02 * s / (3.0 * w)) / v02);
  }
  BOOST_TEST_MESSAGE(fmt::format("Einstein crystal: worst msd {:.2e}, vacf {:.2e}, D_GK {:.2e}", worst[0], worst[1], worst[2]));
  for (const double e : worst) BOOST_TEST(e < 1e-4);
}

// The same crystal with a correlation window of 1 (an origin every 25 steps, a sample every 5):
// from the origin t_o the motion gives |x(t_o + tau) - x(t_o)|^2 = v0^2 (sin w(t_o + tau) -
// sin w t_o)^2 / w^2 and v(t_o + tau) . v(t_o) = v0^2 cos w(t_o + tau) cos w t_o, averaged in
// the table over the origins t_o = 0.05 m that a lag tau reached before the run's end. The
// table must hold every lag of the window (101), each averaged over the origins that fit, to the
// integrator's accuracy as above.
BOOST_AUTO_TEST_CASE(the_windowed_correlations_average_over_origins) {
  Simulation<3> sim = build<3>(einstein_crystal("window = 1.0\nevery = 5\norigins = 25\n"));
  const double v02 = sim.state.v().squaredNorm() / double(sim.state.particles()), w = 2.0, end = 5.0;
  Observer<3> quiet;
  BOOST_REQUIRE(run(sim, quiet).exit == "completed");
  const Table t = table(sim, "diffusion.csv");
  BOOST_REQUIRE(t.rows.size() == 101);
  double worst_msd = 0.0, worst_vacf = 0.0;
  for (std::size_t k = 0; k < t.rows.size(); ++k) {
    const double tau = 0.01 * double(k);
    BOOST_TEST(t.rows[k][0] == tau, boost::test_tools::tolerance(1e-9));
    double m = 0.0, c = 0.0, n = 0.0;
    for (int o = 0; 0.05 * o + tau <= end + 1e-9; ++o) {
      const double to = 0.05 * o, d = std::sin(w * (to + tau)) - std::sin(w * to);
      m += v02 * d * d / (w * w);
      c += v02 * std::cos(w * (to + tau)) * std::cos(w * to);
      n += 1.0;
    }
    BOOST_TEST(t.rows[k][3] == n);
    worst_msd = std::max(worst_msd, std::abs(t.rows[k][1] - m / n) / (v02 / (w * w)));
    worst_vacf = std::max(worst_vacf, std::abs(t.rows[k][2] - c / n) / v02);
  }
  BOOST_TEST_MESSAGE(fmt::format("windowed: worst msd {:.2e}, vacf {:.2e}", worst_msd, worst_vacf));
  BOOST_TEST(worst_msd < 1e-4);
  BOOST_TEST(worst_vacf < 1e-4);
}
