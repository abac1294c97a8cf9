// The finite-difference Rayleigh-Benard reference (reference/, spam-rb-fd): its conducting state is
// steady, it conserves mass and balances energy, it finds the onset of convection where linear
// theory puts it, and its Nusselt number at Ra = 1e4 is the published one. Coarse grids keep the
// suite fast; each check uses two or three of them to show the error shrinking at second order.
#define BOOST_TEST_MODULE rb_fd
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "spam/reference/rayleigh_benard_fd.hpp"

using namespace spam::reference;

namespace {

const double pi = std::acos(-1.0);

// The change of the total (internal + kinetic + potential) energy from a to b.
double energy_change(const Totals& a, const Totals& b) {
  return (b.internal_energy + b.kinetic_energy + b.potential_energy) - (a.internal_energy + a.kinetic_energy + a.potential_energy);
}

// The layer of height 1 between walls at kT = 1.5 and 0.5 (the defaults), of the given width,
// eta = kappa, grid and perturbation; gravity is set by the caller.
RayleighBenardParameters layer(double width, double eta_kappa, int nx, int ny, double perturbation) {
  RayleighBenardParameters p;
  p.width = width;
  p.eta = p.kappa = eta_kappa;
  p.nx = nx;
  p.ny = ny;
  p.perturbation = perturbation;
  return p;
}

// A layer of height 1 with mean temperature 1 near the Boussinesq limit: dT = eps, gravity from
// g H / (c_p dT) = G, and eta, kappa from the Boussinesq Rayleigh and Prandtl numbers
// (Ra = g (dT - g H / c_p) / (nu chi) with T_mean = H = 1, Pr = nu / chi, chi = kappa / (rho c_p)).
RayleighBenardParameters boussinesq_layer(double Ra, double Pr, double width, int nx, int ny, double eps = 0.2,
                                          double G = 0.1) {
  RayleighBenardParameters p;
  p.width = width;
  p.height = 1.0;
  p.gamma = 2.0;
  const double cp = p.gamma / (p.gamma - 1.0);
  p.t_bottom = 1.0 + 0.5 * eps;
  p.t_top = 1.0 - 0.5 * eps;
  p.g = G * cp * eps;
  const double nu_chi = p.g * (eps - p.g / cp) / Ra;
  const double nu = std::sqrt(nu_chi * Pr), chi = nu_chi / nu;
  p.eta = nu * p.rho_mean;
  p.kappa = chi * p.rho_mean * cp;
  p.nx = nx;
  p.ny = ny;
  return p;
}

// The thermal diffusion time H^2 / chi of such a layer.
double diffusion_time(const RayleighBenardParameters& p) {
  return p.height * p.height * p.rho_mean * p.gamma / (p.gamma - 1.0) / p.kappa;
}

// The growth rate of the kinetic energy, d ln K / dt, least squares over [t1, t2] (in the time unit
// `unit`), from samples at 40 equal intervals.
double kinetic_growth_rate(RayleighBenardFD& fd, double t1, double t2, double unit) {
  fd.advance_to(t1 * unit);
  double st = 0, sk = 0, stt = 0, stk = 0;
  const int n = 41;
  for (int k = 0; k < n; ++k) {
    const double t = t1 + (t2 - t1) * k / (n - 1);
    fd.advance_to(t * unit);
    const double lk = std::log(fd.sample().kinetic_energy);
    st += t;
    sk += lk;
    stt += t * t;
    stk += t * lk;
  }
  return (n * stk - st * sk) / (n * stt - st * st);
}

// The largest |r| of the discrete hydrostatic balance at the interior y faces of column 0,
// r = (p_j - p_(j-1)) / dy + g (rho_j + rho_(j-1)) / 2, relative to g rho_mean.
double hydrostatic_residual(const RayleighBenardFD& fd) {
  const auto& p = fd.parameters();
  const double dy = p.height / p.ny;
  double r = 0.0;
  for (int j = 1; j < p.ny; ++j)
    r = std::max(r, std::abs((fd.pressure(0, j) - fd.pressure(0, j - 1)) / dy +
                             p.g * 0.5 * (fd.density(0, j) + fd.density(0, j - 1))));
  return r / (p.g * p.rho_mean);
}

}  // namespace

// (a) The conducting state. A strongly stratified layer (g H = 3 dT: the exact hydrostatic density
// goes as T^2, nine to one between the walls; it is subadiabatic, g H / (c_p dT) = 1.5, so stable
// at any R): sampled on the grid, the exact profile misses the discrete balance by the
// truncation error of the two-point pressure difference and the mean density at a face, h^2
// (p''' / 24 + g rho'' / 8): second order, so a grid twice as fine has a quarter of it. Left to
// itself the discrete state settles into its own balance: the velocities it picks up on the way,
// and the temperature's departure from the line, are of the same order. The tolerances: the
// ratio between the two grids within [3.5, 4.5] (exactly 4 up to the next order, h^4, a few per
// cent at 16 cells); the sizes on the coarse grid (measured: residual 6.0e-4 g rho_mean, speed
// 7.1e-4 against a sound speed of 1.2, |T - T_linear| 5.4e-4 dT) below twice the measured ones.
BOOST_AUTO_TEST_CASE(conducting_state_is_steady_to_truncation_order) {
  double residual[2], speed[2], departure[2];
  for (int k = 0; k < 2; ++k) {
    RayleighBenardParameters p = layer(1.0, 0.02, 4, 16 << k, 0.0);
    p.g = 3.0;
    RayleighBenardFD fd(p);
    residual[k] = hydrostatic_residual(fd);
    speed[k] = departure[k] = 0.0;
    // Ten sound crossings (c = sqrt(gamma T) ~ 1.4), sampled 200 times.
    for (int s = 1; s <= 200; ++s) {
      fd.advance_to(0.05 * s);
      speed[k] = std::max(speed[k], fd.sample().max_speed);
      for (int j = 0; j < p.ny; ++j)
        departure[k] = std::max(departure[k], std::abs(fd.temperature(0, j) - fd.conducting_temperature(fd.y(j))));
    }
    BOOST_TEST_MESSAGE("ny = " << p.ny << ": hydrostatic residual " << residual[k] << ", largest speed " << speed[k]
                               << ", largest |T - T_linear| " << departure[k]);
    // Nothing varies along x: the flow stays vertical, and the heat flux is the conduction's.
    BOOST_TEST(std::abs(fd.vx(1, p.ny / 2)) <= 1e-12 * speed[k]);
    BOOST_TEST(fd.sample().nusselt_bottom == 1.0,
               boost::test_tools::tolerance(10 * departure[k] / (p.t_bottom - p.t_top)));
  }
  BOOST_TEST(residual[0] / residual[1] >= 3.5);
  BOOST_TEST(residual[0] / residual[1] <= 4.5);
  BOOST_TEST(speed[0] / speed[1] >= 3.5);
  BOOST_TEST(speed[0] / speed[1] <= 4.5);
  BOOST_TEST(departure[0] / departure[1] >= 3.5);
  BOOST_TEST(departure[0] / departure[1] <= 4.5);
  BOOST_TEST(residual[0] < 1.2e-3);
  BOOST_TEST(speed[0] < 1.4e-3);
  BOOST_TEST(departure[0] < 1.1e-3);
}

// (a') With g H = dT the hydrostatic density is uniform (p = rho T, dp/dy = rho dT/dy = -rho g),
// the profile of cases/rayleigh-benard; the discrete balance is then exact, and the velocities
// stay at round-off: below 1e-12 of the sound speed after a thousand steps.
BOOST_AUTO_TEST_CASE(uniform_density_conducting_state_is_exact) {
  RayleighBenardParameters p = layer(2.0, 0.01, 16, 8, 0.0);
  p.g = 1.0;
  RayleighBenardFD fd(p);
  BOOST_TEST(hydrostatic_residual(fd) < 1e-13);
  for (int s = 0; s < 1000; ++s) fd.step(fd.stable_dt());
  BOOST_TEST(fd.sample().max_speed < 1e-12);
  BOOST_TEST(fd.sample().nusselt_bottom == 1.0, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(fd.sample().nusselt_top == 1.0, boost::test_tools::tolerance(1e-12));
}

// (b) Conservation while convection sets in (the parameters of cases/rayleigh-benard scaled to
// H = 1: R = 1e4, eta = kappa = 0.01, g H = dT = 1, a 5 % perturbation, up to t = 20, when the
// rolls have formed and carry heat). Mass: the fluxes through a face leave one cell and enter the
// other and none crosses a wall, so the total changes only by round-off (1e-13 relative: ~1e3
// steps of sums over ~2000 cells, each rounding at 1e-16). Energy: internal + kinetic + potential
// changes by the heat in through the hot wall less that out through the cold one, up to the
// discretisation error of the kinetic energy's advection (pressure work, dissipation, gravity's
// work and the wall heat balance exactly on the grid), second order: a grid twice as fine has
// about a quarter of the imbalance (measured 2.0e-5 and 5.4e-6 of the heat in on 32 x 16 and
// 64 x 32, then 1.4e-6 on 128 x 64; 16 x 8 is not yet in the asymptotic range), so the ratio
// within [3, 5] and the coarse imbalance below twice the measured one.
BOOST_AUTO_TEST_CASE(mass_is_conserved_and_energy_balances) {
  double imbalance[2];
  for (int k = 0; k < 2; ++k) {
    RayleighBenardParameters p = layer(2.0, 0.01, 32 << k, 16 << k, 0.05);
    p.g = gravity_for_rayleigh(p, 1e4);
    RayleighBenardFD fd(p);
    const Totals a = fd.totals();
    fd.advance_to(20.0);
    const Totals b = fd.totals();
    const double change = energy_change(a, b);
    imbalance[k] = std::abs(change - (b.heat_in - b.heat_out)) / b.heat_in;
    BOOST_TEST_MESSAGE(p.nx << " x " << p.ny << ": mass change " << (b.mass - a.mass) / a.mass << ", heat in "
                            << b.heat_in << ", out " << b.heat_out << ", kinetic " << b.kinetic_energy
                            << ", energy imbalance / heat in " << imbalance[k] << ", Nusselt "
                            << fd.sample().nusselt_bottom);
    BOOST_TEST(std::abs(b.mass - a.mass) / a.mass < 1e-13);
    BOOST_TEST(fd.sample().nusselt_bottom > 1.1);  // convection has set in
  }
  BOOST_TEST(imbalance[0] < 4e-5);
  BOOST_TEST(imbalance[0] / imbalance[1] >= 3.0);
  BOOST_TEST(imbalance[0] / imbalance[1] <= 5.0);
}

// (b') That the rest balances exactly: with a perturbation of 1e-4 the flow stays linear, the
// advection of kinetic energy (cubic in v) vanishes to round-off, and so does the imbalance: below
// 1e-12 of the heat in (measured 6e-14) while the kinetic energy grows to ~1e-8.
BOOST_AUTO_TEST_CASE(energy_balances_to_round_off_in_the_linear_regime) {
  RayleighBenardParameters p = layer(2.0, 0.01, 16, 8, 1e-4);
  p.g = gravity_for_rayleigh(p, 1e4);
  RayleighBenardFD fd(p);
  const Totals a = fd.totals();
  fd.advance_to(5.0);
  const Totals b = fd.totals();
  const double change = energy_change(a, b);
  BOOST_TEST_MESSAGE("kinetic energy " << b.kinetic_energy << ", imbalance / heat in "
                                       << (change - (b.heat_in - b.heat_out)) / b.heat_in);
  BOOST_TEST(b.kinetic_energy > 1e-9);
  BOOST_TEST(std::abs(change - (b.heat_in - b.heat_out)) < 1e-12 * b.heat_in);
}

// (c) The onset of convection near the Boussinesq limit (dT / T = 0.2, g H / (c_p dT) = 0.1,
// Pr = 1) in the critical cell, W = 2 pi H / 3.117, against the linear stability of the layer
// between two no-slip walls (Chandrasekhar, Hydrodynamic and Hydromagnetic Stability (1961),
// Ch. II; Reid & Harris, Phys. Fluids 1, 102 (1958)): critical Ra = 1707.76 at k H = 3.117. The
// kinetic energy of the mode grows as exp(2 sigma t); the linear problem at k H = 3.117, Pr = 1,
// solved by Chebyshev collocation (60 points, converged to five digits; it gives sigma = 0 at
// 1707.76), has 2 sigma H^2 / chi = -3.2534 at Ra = 1500 and +4.2926 at Ra = 2000. The
// perturbation decays at 1500 and grows at 2000 on both grids (16 x 12 and 32 x 24). The rates are
// fitted over 0.2 to 0.4 diffusion times (by 0.2 the other modes have died: fits from 0.2, 0.3 or
// 0.4 on agree to 1e-4). Their grid error is second order (measured 28 % and 7.4 % at Ra = 1500,
// 22 % and 6.0 % at 2000), so the Richardson extrapolation (4 r_fine - r_coarse) / 3 is within
// 0.8 % of theory (-3.229, 4.322); 2 % leaves room for the next order and for the departure from
// Boussinesq (0.4 % between dT / T = 0.2 and 0.05). Interpolating the extrapolated rates linearly
// to zero gives the threshold (measured 1713.8); the straight line through the exact rates
// crosses at 1715.6 (sigma is slightly curved in Ra), so within 1.5 % of 1707.76.
BOOST_AUTO_TEST_CASE(onset_of_convection_at_the_critical_rayleigh_number, *boost::unit_test::label("long")) {
  const double width = 2 * pi / 3.117;
  const double theory[2] = {-3.2534, 4.2926};
  const double Ra[2] = {1500.0, 2000.0};
  double rate[2][2];
  for (int grid = 0; grid < 2; ++grid)
    for (int r = 0; r < 2; ++r) {
      RayleighBenardParameters p = boussinesq_layer(Ra[r], 1.0, width, 16 << grid, 12 << grid);
      p.perturbation = 1e-3 * (p.t_bottom - p.t_top);
      RayleighBenardFD fd(p);
      rate[grid][r] = kinetic_growth_rate(fd, 0.2, 0.4, diffusion_time(p));
      BOOST_TEST_MESSAGE("Ra = " << Ra[r] << " (R = " << rayleigh_number(p) << "), " << p.nx << " x " << p.ny
                                 << ": d ln K / dt = " << rate[grid][r] << " chi / H^2 (theory " << theory[r] << ")");
    }
  BOOST_TEST(rate[0][0] < 0.0);
  BOOST_TEST(rate[1][0] < 0.0);
  BOOST_TEST(rate[0][1] > 0.0);
  BOOST_TEST(rate[1][1] > 0.0);
  double extrapolated[2];
  for (int r = 0; r < 2; ++r) {
    extrapolated[r] = (4 * rate[1][r] - rate[0][r]) / 3;
    BOOST_TEST(extrapolated[r] == theory[r], boost::test_tools::tolerance(0.02));
  }
  const double threshold = Ra[0] + (Ra[1] - Ra[0]) * -extrapolated[0] / (extrapolated[1] - extrapolated[0]);
  BOOST_TEST_MESSAGE("critical Rayleigh number from the extrapolated rates " << threshold);
  BOOST_TEST(threshold == 1707.76, boost::test_tools::tolerance(0.015));
}

// (d) Steady rolls at Ra = 1e4, Pr = 0.71, in W = 2 H (one pair of rolls), near the Boussinesq
// limit as in (c), against the Galerkin solutions of Clever & Busse, J. Fluid Mech. 65, 625
// (1974): Nu = 2.661 for 2D rolls between no-slip walls at Ra = 1e4, Pr = 0.71, k H = 3.117
// (as quoted by 2D convection benchmarks, e.g. the MushyLayer code's Rayleigh-Benard test);
// k H = pi here changes Nu by 0.1 % (measured: 48 x 24 cells, W = 2 and 2.016). The gas's
// Nusselt number counts the heat the adiabatic gradient conducts, so the Boussinesq one is
// Nu_B = (Nu - G) / (1 - G), G = 0.1. Grids 16 x 8, 24 x 12 and 32 x 16 give Nu = 2.697, 2.580,
// 2.541 (Nu_B = 2.886, 2.756, 2.712): the observed order is about 2 (measured 2.14; within
// [1.5, 3]), and the Richardson extrapolation from the two finer grids is 2.491, Nu_B = 2.657,
// 0.2 % below Clever & Busse (finer grids, 64 x 32 and 96 x 48, give 2.4908 too). The tolerance,
// 1.5 %, covers the coarse grids' next-order error and the 0.05 % departure from Boussinesq (Nu_B
// at dT / T = 0.05).
BOOST_AUTO_TEST_CASE(nusselt_number_of_steady_rolls_at_rayleigh_1e4) {
  const int nx[3] = {16, 24, 32};
  double nusselt[3];
  for (int k = 0; k < 3; ++k) {
    RayleighBenardParameters p = boussinesq_layer(1e4, 0.71, 2.0, nx[k], nx[k] / 2);
    p.perturbation = 0.1 * (p.t_bottom - p.t_top);
    RayleighBenardFD fd(p);
    fd.advance_to(0.45 * diffusion_time(p));
    const Sample s = fd.sample();
    nusselt[k] = s.nusselt_bottom;
    BOOST_TEST_MESSAGE(p.nx << " x " << p.ny << ": Nu = " << s.nusselt_bottom << " (top " << s.nusselt_top
                            << "), Boussinesq Nu = " << boussinesq_nusselt(p, s.nusselt_bottom)
                            << ", R = " << rayleigh_number(p) << ", Ra = " << boussinesq_rayleigh_number(p));
    // Steady: the same heat leaves as enters (within 0.1 %, the last drift of the approach).
    BOOST_TEST(s.nusselt_top == s.nusselt_bottom, boost::test_tools::tolerance(1e-3));
    // One pair of rolls: vy at mid-height changes sign twice around the period.
    int changes = 0;
    for (int i = 0; i < p.nx; ++i)
      if ((fd.vy_face(i, p.ny / 2) > 0) != (fd.vy_face((i + 1) % p.nx, p.ny / 2) > 0)) ++changes;
    BOOST_TEST(changes == 2);
  }
  // The order from three grids of spacing h = 1/8, 1/12, 1/16: (Nu_8 - Nu_12) / (Nu_12 - Nu_16)
  // = (8^-p - 12^-p) / (12^-p - 16^-p), solved for p by bisection.
  const double ratio = (nusselt[0] - nusselt[1]) / (nusselt[1] - nusselt[2]);
  double lo = 0.5, hi = 4.0;
  for (int it = 0; it < 60; ++it) {
    const double q = 0.5 * (lo + hi);
    const double f = (std::pow(8.0, -q) - std::pow(12.0, -q)) / (std::pow(12.0, -q) - std::pow(16.0, -q));
    (f < ratio ? lo : hi) = q;  // f grows with q
  }
  const double order = 0.5 * (lo + hi);
  const double factor = std::pow(16.0 / 12.0, 2.0);
  const double extrapolated = (factor * nusselt[2] - nusselt[1]) / (factor - 1.0);
  const RayleighBenardParameters p = boussinesq_layer(1e4, 0.71, 2.0, 32, 16);
  BOOST_TEST_MESSAGE("observed order " << order << ", extrapolated Nu = " << extrapolated
                                       << ", Boussinesq Nu = " << boussinesq_nusselt(p, extrapolated));
  BOOST_TEST(order >= 1.5);
  BOOST_TEST(order <= 3.0);
  BOOST_TEST(boussinesq_nusselt(p, extrapolated) == 2.661, boost::test_tools::tolerance(0.015));
}

// Bad parameters are refused with the parameter's name and what was expected.
BOOST_AUTO_TEST_CASE(bad_parameters_are_refused) {
  RayleighBenardParameters p;
  p.eta = p.kappa = 0.1;
  BOOST_CHECK_NO_THROW(validate(p));
  const auto message = [](RayleighBenardParameters q) {
    try {
      validate(q);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  RayleighBenardParameters q = p;
  q.eta = -1.0;
  BOOST_TEST(message(q).rfind("eta: expected", 0) == 0u);
  q = p;
  q.t_bottom = 0.4;
  BOOST_TEST(message(q).rfind("t-bottom: expected", 0) == 0u);
  q = p;
  q.ny = 1;
  BOOST_TEST(message(q).rfind("ny: expected", 0) == 0u);
  q = p;
  q.gamma = std::nan("");
  BOOST_TEST(message(q).rfind("gamma: expected", 0) == 0u);
  BOOST_CHECK_THROW(RayleighBenardFD{q}, std::invalid_argument);
}
