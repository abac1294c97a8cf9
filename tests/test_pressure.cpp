// The pressure tensor (the `pressure` diagnostic, md/pressure.hpp): against a brute-force sum
// over all pairs of the same configuration, the virial theorem of a harmonic chain, the
// Lennard-Jones fluid against the equation of state of Johnson, Zollweg & Gubbins (Mol. Phys.
// 78, 591 (1993)), and a continuum at rest against its equation of state.
#define BOOST_TEST_MODULE pressure
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <numbers>
#include <random>

#include <omp.h>

#include <fmt/format.h>

#include "spam/app/case_loader.hpp"
#include "spam/md/pressure.hpp"
#include "support.hpp"

using namespace spam;

namespace {

template <int D>
Simulation<D> build(const std::string& body) {
  return test::case_from_text<D>("pressure", body);
}

// The diagnostic's row at the simulation's present state: pressure, then the components.
template <int D>
std::vector<double> row(Simulation<D>& sim) {
  std::vector<double> out;
  for (auto& d : sim.diagnostics)
    if (d->name() == "pressure") d->values(sim.system, sim.state, sim.time, out);
  BOOST_REQUIRE(out.size() == std::size_t(1 + D * (D + 1) / 2));
  return out;
}

// (sum m v v^T + sum over all pairs r_ij f_ij^T) / V by the minimum image over every pair: no
// neighbour list, no cell, the force from the potential's closed form.
template <int D, class Force>
Eigen::Matrix<double, D, D> brute_force(const Simulation<D>& sim, double cutoff, Force force_over_r) {
  const auto x = sim.state.x();
  const auto v = sim.state.v();
  Eigen::Matrix<double, D, D> p = Eigen::Matrix<double, D, D>::Zero();
  const Box<D>& box = sim.system.box();
  for (Eigen::Index i = 0; i < x.cols(); ++i) {
    p += v.col(i) * v.col(i).transpose();
    for (Eigen::Index j = i + 1; j < x.cols(); ++j) {
      const Vec<D> r = box.minimum_image(Vec<D>(x.col(i) - x.col(j)));
      const double r2 = r.squaredNorm();
      if (r2 < cutoff * cutoff) p += r * (force_over_r(r2) * r).transpose();
    }
  }
  return p / box.length().prod();
}

// -phi'(r) / r: Lennard-Jones (epsilon = sigma = 1), and the paper's Eq. 27, phi = s^8 - 2 s^4
// with s = 2 - r^2, so 16 (s^7 - s^3), within r^2 < 2.
double lj_force_over_r(double r2) {
  const double s6 = 1.0 / (r2 * r2 * r2);
  return 24.0 * s6 * (2.0 * s6 - 1.0) / r2;
}
double hoover_force_over_r(double r2) { return 16.0 * (std::pow(2.0 - r2, 7) - std::pow(2.0 - r2, 3)); }

}  // namespace

// A Lennard-Jones configuration off its lattice (random displacements up to 0.15 sigma, random
// velocities) in a periodic box: the diagnostic's tensor is the brute-force sum to round-off
// (1e-12 of the largest component: sums of ~10^4 terms of either sign), and the frames' per-
// particle shares add up to it.
BOOST_AUTO_TEST_CASE(the_virial_is_the_sum_over_all_pairs) {
  Simulation<3> sim = build<3>(R"(
[particles]
lattice = "fcc"
cells = [4, 4, 4]
density = 0.8
[box]
periodic = [true, true, true]
[[terms]]
type = "pair"
potential = "lennard_jones"
cutoff = 2.5
[[initial]]
type = "maxwell"
temperature = 1.5
[[diagnostics]]
type = "pressure"
per_particle = true
[integrator]
type = "verlet"
dt = 0.005
[[stages]]
name = "run"
duration = 0.005
thermo_interval = 0.005
)");
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.15, 0.15);
  for (Eigen::Index i = 0; i < sim.state.x().cols(); ++i)
    for (int a = 0; a < 3; ++a) sim.state.x()(a, i) += u(rng);
  const Eigen::Matrix3d expected = brute_force<3>(sim, 2.5, lj_force_over_r);
  const std::vector<double> got = row(sim);
  const double scale = expected.cwiseAbs().maxCoeff();
  BOOST_TEST(std::abs(got[0] - expected.trace() / 3.0) < 1e-12 * scale);
  const int order[6][2] = {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}};
  for (int k = 0; k < 6; ++k) BOOST_TEST(std::abs(got[std::size_t(1 + k)] - expected(order[k][0], order[k][1])) < 1e-12 * scale);
  // The configuration is disordered: the off-diagonal components are not zero by symmetry.
  BOOST_TEST(std::abs(expected(0, 1)) > 1e-3 * scale);

  auto& d = *sim.diagnostics.front();
  const auto arrays = d.particle_arrays(sim.system, sim.state, sim.time);
  BOOST_REQUIRE(arrays.size() == 1);
  BOOST_TEST(arrays[0].name == "pressure_volume");
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < arrays[0].values.size() / 9; ++i)
    sum += Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(arrays[0].values.data() + 9 * i);
  BOOST_TEST((sum / sim.system.box().length().prod() - expected).cwiseAbs().maxCoeff() < 1e-12 * scale);
}

// The paper's Eq. 27 potential in 2D, and particles out of each other's range (an ideal gas):
// the kinetic part alone, P = N kT / V with D N kT = sum m v^2, exactly.
BOOST_AUTO_TEST_CASE(the_2d_virial_and_the_ideal_gas) {
  const std::string body = R"(
[particles]
lattice = "square"
columns = 12
rows = 12
spacing = {}
[box]
periodic = [true, true]
[[terms]]
type = "pair"
potential = "hoover"
[[initial]]
type = "maxwell"
temperature = 0.3
[[initial]]
type = "sine_wave"
field = "displacement"
amplitude = 0.1
wavelength = 3.7
[[diagnostics]]
type = "pressure"
[integrator]
type = "verlet"
dt = 0.01
[[stages]]
name = "run"
duration = 0.01
thermo_interval = 0.01
)";
  {
    Simulation<2> sim = build<2>(fmt::format(fmt::runtime(body), 0.9));
    const Eigen::Matrix2d expected = brute_force<2>(sim, std::sqrt(2.0), hoover_force_over_r);
    const std::vector<double> got = row(sim);
    const double scale = expected.cwiseAbs().maxCoeff();
    BOOST_TEST(std::abs(got[0] - expected.trace() / 2.0) < 1e-12 * scale);
    BOOST_TEST(std::abs(got[1] - expected(0, 0)) < 1e-12 * scale);
    BOOST_TEST(std::abs(got[2] - expected(1, 1)) < 1e-12 * scale);
    BOOST_TEST(std::abs(got[3] - expected(0, 1)) < 1e-12 * scale);
    BOOST_TEST(std::abs(expected(0, 0) - expected(1, 1)) > 1e-3 * scale);  // the wave along x makes it anisotropic
  }
  {
    Simulation<2> sim = build<2>(fmt::format(fmt::runtime(body), 1.7));  // neighbours 1.7 apart, less 0.2: beyond sqrt 2
    const double n = double(sim.state.particles());
    const double kt = sim.state.v().squaredNorm() / (2.0 * n);
    BOOST_TEST(row(sim)[0] == n * kt / sim.system.box().length().prod(), boost::test_tools::tolerance(1e-13));
  }
}

namespace {

// The last row of a run against the brute-force sums over all pairs of its final state.
template <int D, class Force, class Energy>
void check_tallied_row(Simulation<D>& sim, const test::ThermoRows<D>& rows, double cutoff, Force force, Energy energy) {
  const auto expected = brute_force<D>(sim, cutoff, force);
  const auto x = sim.state.x();
  double u = 0.0;
  for (Eigen::Index i = 0; i < x.cols(); ++i)
    for (Eigen::Index j = i + 1; j < x.cols(); ++j) {
      const double r2 = sim.system.box().minimum_image(Vec<D>(x.col(i) - x.col(j))).squaredNorm();
      if (r2 < cutoff * cutoff) u += energy(r2);
    }
  const std::size_t last = rows.rows.size() - 1;
  const double scale = expected.cwiseAbs().maxCoeff();
  BOOST_TEST(std::abs(rows.rows[last].potential - u) < 1e-12 * std::abs(u));
  BOOST_TEST(std::abs(rows.at(last, "pressure") - expected.trace() / D) < 1e-12 * scale);
  for (int a = 0; a < D; ++a) BOOST_TEST(std::abs(rows.at(last, fmt::format("P_{}{}", "xyz"[a], "xyz"[a])) - expected(a, a)) < 1e-12 * scale);
  BOOST_TEST(std::abs(rows.at(last, "P_xy") - expected(0, 1)) < 1e-12 * scale);
  // Two reads a row (the energy, the virial), one term.
  BOOST_TEST(sim.system.tallies_read() == 2 * (rows.rows.size() - 1));
}

}  // namespace

// The steps that end on a thermo row sum the energy and the virial inside the force loop, as
// LAMMPS's pair styles do on the steps its eflag and vflag ask for (System::tally_evaluations):
// each row then reads those sums instead of passing over the pairs twice more. A Lennard-Jones
// liquid stepped by Verlet with a row every step, on one thread and on two (each with a part of
// its own), and Eq. 27's 2D lattice on the hand-written loop and on the general loop (a pair term
// on a named group): the last
// row's energy and pressure tensor are the brute-force sums over all pairs of the state it
// describes, to round-off (1e-12 of the largest term: sums of ~10^4 terms of either sign), and
// every row after the first read both from the tally (the first, at t = 0, follows no step).
BOOST_AUTO_TEST_CASE(the_force_loop_tallies_what_a_thermo_row_reads) {
  const std::string lj_body = R"(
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
temperature = 1.5
[[diagnostics]]
type = "pressure"
[integrator]
type = "verlet"
dt = 0.004
[[stages]]
name = "run"
duration = 0.08
thermo_interval = 0.004
)";
  const auto lj_energy = [](double r2) {
    const auto phi = [](double q2) {
      const double s6 = 1.0 / (q2 * q2 * q2);
      return 4.0 * (s6 * s6 - s6);
    };
    return phi(r2) - phi(2.5 * 2.5);
  };
  // Threads and chunks as asked, the suite's one thread and default chunks again at the end.
  struct Threads {
    explicit Threads(int n) {
      omp_set_num_threads(n);
      particles_per_thread() = 1;
    }
    ~Threads() {
      omp_set_num_threads(1);
      particles_per_thread() = 2000;
    }
  };
  for (const int threads : {1, 2}) {
    BOOST_TEST_CONTEXT("threads " << threads) {
      Simulation<3> sim = build<3>(lj_body);
      test::ThermoRows<3> rows;
      {
        const Threads on(threads);
        BOOST_REQUIRE(run(sim, rows).exit == "completed");
      }
      BOOST_REQUIRE(rows.rows.size() == 21);
      check_tallied_row(sim, rows, 2.5, lj_force_over_r, lj_energy);
    }
  }
  // Eq. 27's lattice on the hand-written loop (every pair: the virial as fdotr, with the rows
  // that wrap across the periodic faces) on one thread and two, and on the general loop (a named
  // group).
  for (const std::string groups : {"", "groups = [\"bulk\"]"})
    for (const int threads : {1, 2}) {
      BOOST_TEST_CONTEXT("2D, " << (groups.empty() ? "every pair" : groups) << ", threads " << threads) {
        Simulation<2> sim = build<2>(R"(
[particles]
lattice = "triangular"
columns = 12
rows = 12
spacing = 1.0
[box]
periodic = [true, true]
[[terms]]
type = "pair"
potential = "hoover"
)" + groups + R"(
[[initial]]
type = "maxwell"
temperature = 0.3
[[diagnostics]]
type = "pressure"
[integrator]
type = "verlet"
dt = 0.01
[[stages]]
name = "run"
duration = 0.1
thermo_interval = 0.01
)");
        test::ThermoRows<2> rows;
        {
          const Threads on(threads);
          BOOST_REQUIRE(run(sim, rows).exit == "completed");
        }
        check_tallied_row(sim, rows, std::sqrt(2.0), hoover_force_over_r,
                          [](double r2) { return std::pow(2.0 - r2, 8) - 2.0 * std::pow(2.0 - r2, 4); });
      }
    }
}

// The virial theorem on a harmonic chain: N = 64 particles in a periodic box of length N a,
// closed by springs of rest length d = 0.9 a (stretched: tension). With bond stretches
// delta_b (sum delta_b = 0 exactly in the ring), P L = 2 K - kappa sum (a + delta_b)(a - d +
// delta_b) = 2 K - 2 U_thermal - kappa N a (a - d), U_thermal = kappa/2 sum delta_b^2. So at
// every instant P L + kappa N a (a - d) = 2 (K - U_thermal), checked to round-off; and in the
// time average K = U_thermal (equipartition between the kinetic and potential energy of each
// normal mode), so that the chain's pressure is its static tension at any temperature: no
// thermal pressure in a harmonic crystal. The time average of each mode's K - U oscillates at
// twice its frequency: over T it is at most E_k / (omega_k T), so the mean of P L + kappa N a
// (a - d) is bounded by 2 E / (omega_min T), omega_min = 2 sin(pi / N) (about 0.098).
BOOST_AUTO_TEST_CASE(a_harmonic_chain_has_no_thermal_pressure) {
  Simulation<1> sim = build<1>(R"(
[particles]
lattice = "chain"
count = 64
spacing = 1.0
[box]
periodic = [true]
[[terms]]
type = "harmonic_bonds"
stiffness = 1.0
length = 0.9
closed = true
[[initial]]
type = "maxwell"
temperature = 0.05
zero_momentum = true
[[diagnostics]]
type = "pressure"
[integrator]
type = "verlet"
dt = 0.02
[[stages]]
name = "run"
duration = 2000.0
thermo_interval = 0.1
)");
  const double n = 64.0, a = 1.0, d = 0.9, L = sim.system.box().length()[0];
  BOOST_REQUIRE(std::abs(L - n * a) < 1e-12);
  const double static_tension = -n * a * (a - d) / L;  // P of the chain at rest: -kappa (a - d) a / a
  test::ThermoRows<1> rows;
  BOOST_REQUIRE(run(sim, rows).exit == "completed");
  const std::vector<double> p = rows["pressure"], kinetic = rows.kinetic();
  const double u_static = 0.5 * n * (a - d) * (a - d);
  double mean = 0.0, worst = 0.0, energy = 0.0;
  // The thermo row's potential energy is not kept by Rows; the instantaneous identity is checked
  // on the kinetic column: P L + kappa N a (a - d) - 2 K = -2 U_thermal <= 0.
  for (std::size_t k = 0; k < p.size(); ++k) {
    const double excess = p[k] * L + n * a * (a - d);
    worst = std::max(worst, excess - 2.0 * kinetic[k]);
    mean += excess;
    energy = std::max(energy, 2.0 * kinetic[k]);
  }
  mean /= double(p.size());
  BOOST_TEST(worst <= 1e-12);
  const double e = 0.5 * energy;  // the largest kinetic energy seen: no more than the total thermal energy
  const double bound = 2.0 * e / (2.0 * std::sin(std::numbers::pi / n) * 2000.0);
  BOOST_TEST_MESSAGE(fmt::format("harmonic chain: <P L> + kappa N a (a - d) = {:.3e}, bound {:.3e}; static P {:.4f}, "
                                 "thermal 2K/L would add {:.4f}; U_static {:.2f}",
                                 mean, bound, static_tension, energy / L, u_static));
  BOOST_TEST(std::abs(mean) < bound);
  // A thermal pressure N kT / L (the ideal-gas part alone) would be about 2 <K> / L: the bound
  // is well below it, so the test tells the two apart.
  BOOST_TEST(bound < 0.1 * energy);
}

namespace {
// The pressure of the full Lennard-Jones fluid by the modified Benedict-Webb-Rubin equation of
// Johnson, Zollweg & Gubbins (1993): their Eq. 5 with the 32 coefficients of their Table 10 and
// gamma = 3. This implementation puts the critical point at T = 1.313, rho = 0.310, P = 0.130,
// the values the paper reports for its equation.
double jzg_pressure(double T, double rho) {
  static constexpr double x[33] = {0.0,
                                   0.8623085097507421,
                                   2.976218765822098,
                                   -8.402230115796038,
                                   0.1054136629203555,
                                   -0.8564583828174598,
                                   1.582759470107601,
                                   0.7639421948305453,
                                   1.753173414312048,
                                   2.798291772190376e3,
                                   -4.8394220260857657e-2,
                                   0.9963265197721935,
                                   -3.698000291272493e1,
                                   2.084012299434647e1,
                                   8.305402124717285e1,
                                   -9.574799715203068e2,
                                   -1.477746229234994e2,
                                   6.398607852471505e1,
                                   1.603993673294834e1,
                                   6.805916615864377e1,
                                   -2.791293578795945e3,
                                   -6.245128304568454,
                                   -8.116836104958410e3,
                                   1.488735559561229e1,
                                   -1.059346754655084e4,
                                   -1.131607632802822e2,
                                   -8.867771540418822e3,
                                   -3.986982844450543e1,
                                   -4.689270299917261e3,
                                   2.593535277438717e2,
                                   -2.694523589434903e3,
                                   -7.218487631550215e2,
                                   1.721802063863269e2};
  const double T2 = T * T, T3 = T2 * T, T4 = T2 * T2;
  const double a[8] = {x[1] * T + x[2] * std::sqrt(T) + x[3] + x[4] / T + x[5] / T2,
                       x[6] * T + x[7] + x[8] / T + x[9] / T2,
                       x[10] * T + x[11] + x[12] / T,
                       x[13],
                       x[14] / T + x[15] / T2,
                       x[16] / T,
                       x[17] / T + x[18] / T2,
                       x[19] / T2};
  const double b[6] = {x[20] / T2 + x[21] / T3, x[22] / T2 + x[23] / T4, x[24] / T2 + x[25] / T3,
                       x[26] / T2 + x[27] / T4, x[28] / T2 + x[29] / T3, x[30] / T2 + x[31] / T3 + x[32] / T4};
  double p = rho * T;
  for (int i = 0; i < 8; ++i) p += a[i] * std::pow(rho, i + 2);
  const double F = std::exp(-3.0 * rho * rho);
  for (int i = 0; i < 6; ++i) p += F * b[i] * std::pow(rho, 2 * i + 3);
  return p;
}
}  // namespace

BOOST_AUTO_TEST_CASE(the_equation_of_state_reproduces_its_critical_point) {
  // dP/drho = 0 at (1.313, 0.310), and P = 0.130 there (JZG's Table 11), by central differences.
  const double h = 1e-4, T = 1.313, r = 0.310;
  const double slope = (jzg_pressure(T, r + h) - jzg_pressure(T, r - h)) / (2 * h);
  BOOST_TEST(std::abs(slope) < 1e-3);  // 0 at the critical point; 0.8 at 1.5 T_c, for scale
  BOOST_TEST(jzg_pressure(T, r) == 0.130, boost::test_tools::tolerance(0.005));
}

// The Lennard-Jones fluid at kT = 2, rho = 0.8 (supercritical, well away from any transition):
// 500 atoms cut at 3 sigma, equilibrated by rescaling and then run at constant energy. The
// full potential's pressure is the truncated one's plus the tail correction (16/3) pi rho^2
// [(2/3) r_c^-9 - r_c^-3] (g = 1 beyond r_c), against JZG's equation at the run's mean kinetic
// temperature (3 (N - 1) kT = sum m v^2: no net momentum). Tolerance: three standard errors of
// the mean (blocks of 2 time units, several correlation times of the pressure) plus 1% for
// the equation: JZG fitted their Eq. 5 to simulations at this density with deviations of
// order 1% in P; P's size dependence at N = 500 is of order 1/N.
BOOST_AUTO_TEST_CASE(the_lennard_jones_fluid_meets_its_equation_of_state) {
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
cutoff = 3.0
[[initial]]
type = "maxwell"
temperature = 2.0
zero_momentum = true
exact = true
[[operations]]
type = "rescale"
temperature = 2.0
stages = ["equilibrate"]
[[diagnostics]]
type = "pressure"
[[diagnostics]]
type = "energy_per_atom"
[integrator]
type = "verlet"
dt = 0.004
[[stages]]
name = "equilibrate"
duration = 10.0
thermo_interval = 10.0
[[stages]]
name = "nve"
duration = 40.0
thermo_interval = 0.02
)");
  test::ThermoRows<3> rows;
  BOOST_REQUIRE(run(sim, rows).exit == "completed");
  const double n = double(sim.state.particles()), rho = 0.8, rc = 3.0;
  BOOST_REQUIRE(std::abs(n / sim.system.box().length().prod() - rho) < 1e-12);
  // The per-atom columns (energy_per_atom) are the row's energies over N, to round-off.
  for (std::size_t k = 0; k < rows.rows.size(); ++k) {
    const ThermoRow& r = rows.rows[k];
    BOOST_TEST(rows.at(k, "ke_atom") == r.kinetic / n, boost::test_tools::tolerance(1e-14));
    BOOST_TEST(rows.at(k, "pe_atom") == r.potential / n, boost::test_tools::tolerance(1e-12));
    BOOST_TEST(rows.at(k, "etotal_atom") == r.total() / n, boost::test_tools::tolerance(1e-12));
  }
  const std::size_t first = 2;  // the equilibration stage's rows (start and end)
  const auto [p, p_error] = test::block_mean(rows["pressure"], first, 100);
  std::vector<double> kt = rows.kinetic();
  for (double& k : kt) k *= 2.0 / (3.0 * (n - 1.0));
  const auto [T, T_error] = test::block_mean(kt, first, 100);
  const double tail = 16.0 / 3.0 * std::numbers::pi * rho * rho * (2.0 / 3.0 * std::pow(rc, -9) - std::pow(rc, -3));
  const double expected = jzg_pressure(T, rho);
  const double tolerance = 3.0 * p_error + 0.01 * expected;
  BOOST_TEST_MESSAGE(fmt::format("LJ kT = {:.4f} +- {:.4f}, rho = 0.8: P = {:.4f} +- {:.4f} (tail {:.4f}), JZG {:.4f}: {:+.2f}%",
                                 T, T_error, p + tail, p_error, tail, expected, 100.0 * (p + tail - expected) / expected));
  // Set-up only: after the rescaling stops, the energy shares out anew and the mean kT settles
  // within a few percent of 2 (1.994 here, 2.061 in the sanitized build's trajectory); JZG is
  // taken at the measured kT.
  BOOST_TEST(std::abs(T - 2.0) < 0.1);
  BOOST_TEST(std::abs(p + tail - expected) < tolerance);
  // Without the tail correction (-0.40) the pressure misses by about 8%: the test can tell.
  BOOST_TEST(std::abs(p - expected) > tolerance);
}

// A continuum at rest, uniform (the square lattice of an ideal gas with the energy equation at
// uniform energy, periodic): each particle carries its volume m / rho_i times p_i, so the
// pressure is sum_i (m / rho_i) p(rho_i, e) / V; on the lattice every rho_i is the same
// summation density rho_s, so P = (N m / rho_s) p(rho_s, e) / V, checked to round-off. The
// kernel sum rho_s differs from N m / V by the lattice's quadrature error, so the pressure is
// not N m / V times p / rho by construction.
BOOST_AUTO_TEST_CASE(a_continuum_at_rest_carries_its_equation_of_state) {
  Simulation<2> sim = build<2>(R"(
[particles]
lattice = "square"
columns = 20
rows = 20
spacing = 0.5
mass = 0.3
[box]
periodic = [true, true]
[[terms]]
type = "spam"
kernel = "lucy"
h = 1.5
[terms.eos]
type = "ideal_gas"
gamma = 2.0
[[initial]]
type = "field"
name = "energy"
value = 2.0
[[diagnostics]]
type = "pressure"
[integrator]
type = "rk4"
dt = 0.01
[[stages]]
name = "run"
duration = 0.01
thermo_interval = 0.01
)");
  std::vector<double> rho;
  auto arrays = sim.system.particle_arrays(0.0, sim.state);
  std::vector<double> p_i;
  for (auto& [name, values] : arrays) {
    if (name == "density") rho = values;
    if (name == "pressure") p_i = values;
  }
  BOOST_REQUIRE(rho.size() == sim.state.particles());
  const double n = double(rho.size()), V = sim.system.box().length().prod();
  const double expected = n * 0.3 / rho[0] * p_i[0] / V;
  const std::vector<double> got = row(sim);
  BOOST_TEST(got[0] == expected, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(got[1] == expected, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(std::abs(got[3]) < 1e-12 * expected);
  BOOST_TEST(std::abs(rho[0] - n * 0.3 / V) > 1e-6 * rho[0]);
  // The ideal gas: p = (gamma - 1) rho e, here with 2D's gamma = 2.
  BOOST_TEST(p_i[0] == rho[0] * 2.0, boost::test_tools::tolerance(1e-12));
}
