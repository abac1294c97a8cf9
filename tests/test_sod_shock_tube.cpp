// cases/shock-tube against the exact solution of its Riemann problem (Toro, "Riemann Solvers
// and Numerical Methods for Fluid Dynamics", 3rd ed., ch. 4, solved here independently of
// postproc/sod.py): the waves' positions, each wave's own jump relation on the plateaus beside
// it, no pressure blip at the contact, the L1 error's fall with resolution, momentum to
// round-off. The one thing SPAM with a fixed kernel range gets wrong by design, the pressure
// jump across the contact, is checked against its own independent prediction: the kernel's
// lattice sum at the thinned gas's spacing.
#define BOOST_TEST_MODULE sod_shock_tube
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>

#include <fmt/format.h>

#include "spam/app/case_loader.hpp"
#include "spam/sph/kernels.hpp"

using namespace spam;

namespace {

constexpr double kGamma = 1.4;
struct Gas {
  double rho, u, p;
  double c() const { return std::sqrt(kGamma * p / rho); }
};
const Gas kLeft{1.0, 0.0, 1.0}, kRight{0.125, 0.0, 0.1};

// f_K(p) of Toro's Eq. 4.6 and its derivative: the velocity change across the wave facing K.
std::pair<double, double> wave(double p, const Gas& k) {
  if (p > k.p) {  // shock
    const double A = 2.0 / ((kGamma + 1.0) * k.rho), B = (kGamma - 1.0) / (kGamma + 1.0) * k.p, s = std::sqrt(A / (p + B));
    return {(p - k.p) * s, s * (1.0 - 0.5 * (p - k.p) / (B + p))};
  }
  const double e = (kGamma - 1.0) / (2.0 * kGamma);  // rarefaction
  return {2.0 * k.c() / (kGamma - 1.0) * (std::pow(p / k.p, e) - 1.0), std::pow(p / k.p, -(kGamma + 1.0) / (2.0 * kGamma)) / (k.rho * k.c())};
}

// The star region's pressure and velocity by Newton's iteration (Toro, Sec. 4.3).
std::pair<double, double> star() {
  double p = 0.5 * (kLeft.p + kRight.p);
  for (int k = 0; k < 50; ++k) {
    const auto [fl, dl] = wave(p, kLeft);
    const auto [fr, dr] = wave(p, kRight);
    p -= (fl + fr + kRight.u - kLeft.u) / (dl + dr);
  }
  return {p, 0.5 * (kLeft.u + kRight.u) + 0.5 * (wave(p, kRight).first - wave(p, kLeft).first)};
}

// Exact density at x / t = xi (the contact at x = 0 when t = 0).
double exact_density(double xi) {
  const auto [ps, us] = star();
  const double g1 = (kGamma - 1.0) / (kGamma + 1.0);
  if (xi >= us) {  // right of the contact: the shock into the right gas
    const double S = kRight.c() * std::sqrt((kGamma + 1.0) / (2.0 * kGamma) * ps / kRight.p + (kGamma - 1.0) / (2.0 * kGamma));
    return xi > S ? kRight.rho : kRight.rho * (ps / kRight.p + g1) / (g1 * ps / kRight.p + 1.0);
  }
  const double cs = kLeft.c() * std::pow(ps / kLeft.p, (kGamma - 1.0) / (2.0 * kGamma));
  if (xi < -kLeft.c()) return kLeft.rho;
  if (xi > us - cs) return kLeft.rho * std::pow(ps / kLeft.p, 1.0 / kGamma);
  return kLeft.rho * std::pow(2.0 / (kGamma + 1.0) + g1 / kLeft.c() * (-xi), 2.0 / (kGamma - 1.0));
}

struct Profile {
  std::vector<double> x, rho, u, p;
  double h = 0.0, momentum = 0.0, momentum_scale = 0.0;
};

// The case at `refine` times the shipped spacing, kernel range and time step (1: as shipped),
// its particles at t = 0.2 sorted by x.
Profile run_tube(double refine) {
  const double dx = 0.00125 / refine, h = 0.01 / refine, dt = 1e-4 / refine;
  const auto doc = app::load_case(std::filesystem::path(SPAM_SOURCE_DIR) / "cases/shock-tube/case.toml",
                                  {fmt::format("particles.0.spacing={}", dx), fmt::format("particles.1.spacing={}", dx),
                                   fmt::format("terms.0.h={}", h), fmt::format("integrator.dt={}", dt)});
  Simulation<1> sim = app::build_simulation<1>(doc.root());
  Observer<1> quiet;
  BOOST_REQUIRE(run(sim, quiet).exit == "completed");
  BOOST_REQUIRE_CLOSE(sim.time, 0.2, 1e-9);
  std::vector<double> rho, p;
  for (auto& [name, values] : sim.system.particle_arrays(sim.time, sim.state)) {
    if (name == "density") rho = values;
    if (name == "pressure") p = values;
  }
  const std::size_t n = sim.state.particles();
  BOOST_REQUIRE(rho.size() == n && p.size() == n);
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return sim.state.x()(0, Eigen::Index(a)) < sim.state.x()(0, Eigen::Index(b)); });
  Profile out;
  out.h = h;
  for (const std::size_t i : order) {
    out.x.push_back(sim.state.x()(0, Eigen::Index(i)));
    out.rho.push_back(rho[i]);
    out.u.push_back(sim.state.v()(0, Eigen::Index(i)));
    out.p.push_back(p[i]);
    out.momentum += sim.system.mass(i) * out.u.back();
    out.momentum_scale += sim.system.mass(i) * std::abs(out.u.back());
  }
  return out;
}

// Mean of `f` over the particles with lo < x < hi.
double mean_over(const Profile& s, const std::vector<double>& f, double lo, double hi) {
  double sum = 0.0;
  int n = 0;
  for (std::size_t k = 0; k < s.x.size(); ++k)
    if (s.x[k] > lo && s.x[k] < hi) sum += f[k], ++n;
  BOOST_REQUIRE(n > 0);
  return sum / n;
}

// Where the density first falls through `level` going right from x = lo (linear between
// particles): a wave's position.
double crossing(const Profile& s, double lo, double level) {
  for (std::size_t k = 0; k + 1 < s.x.size(); ++k)
    if (s.x[k] > lo && s.rho[k] >= level && s.rho[k + 1] < level)
      return s.x[k] + (s.x[k + 1] - s.x[k]) * (s.rho[k] - level) / (s.rho[k] - s.rho[k + 1]);
  BOOST_FAIL("no crossing");
  return 0.0;
}

// The L1 density error per unit length over the region of interest [-0.5, 0.5].
double l1_density(const Profile& s) {
  double sum = 0.0;
  int n = 0;
  for (std::size_t k = 0; k < s.x.size(); ++k)
    if (std::abs(s.x[k]) <= 0.5) sum += std::abs(s.rho[k] - exact_density(s.x[k] / 0.2)), ++n;
  return sum / n;
}

// The kernel's lattice sum sum_k a |x_k| |w'(x_k)| over a 1D lattice of spacing a: the factor by
// which the SPAM pressure force on a uniform lattice passes on a pressure (1 in the continuum,
// since the integral of |x| |w'| is that of w).
double lattice_force_factor(double h, double a) {
  const sph::CubicSpline<1> w(h);
  double sum = 0.0;
  for (int k = 1; k * a < h; ++k) sum += 2.0 * a * (k * a) * (k * a) * w.minus_derivative_over_r(k * a);
  return sum;
}

}  // namespace

// The exact solver against Toro's Table 4.3 (test 1, Sod's problem): p* = 0.30313,
// u* = 0.92745, rho*_L = 0.42632, rho*_R = 0.26557, given to five digits.
BOOST_AUTO_TEST_CASE(exact_solution_matches_toro) {
  const auto [ps, us] = star();
  BOOST_TEST(std::abs(ps - 0.30313) < 5e-6);
  BOOST_TEST(std::abs(us - 0.92745) < 5e-6);
  BOOST_TEST(std::abs(exact_density(0.5) - 0.42632) < 5e-6);
  BOOST_TEST(std::abs(exact_density(1.0) - 0.26557) < 5e-6);
}

BOOST_AUTO_TEST_CASE(the_shipped_tube_against_the_exact_solution) {
  const Profile s = run_tube(1.0);
  const double h = s.h, t = 0.2;
  const auto [ps, us] = star();
  const double rho_star_r = exact_density(1.0), rho_star_l = exact_density(0.5);
  const double shock = kRight.c() * std::sqrt((kGamma + 1.0) / (2.0 * kGamma) * ps / kRight.p + (kGamma - 1.0) / (2.0 * kGamma)) * t;
  const double tail = (us - kLeft.c() * std::pow(ps / kLeft.p, (kGamma - 1.0) / (2.0 * kGamma))) * t, contact = us * t;

  // Momentum: every pair force is antisymmetric, so the total stays zero to round-off.
  BOOST_TEST(std::abs(s.momentum) < 1e-12 * s.momentum_scale);

  // The waves' positions, at the density midway across each jump. Measured: the shock 0.085 h
  // ahead, the contact 0.33 h behind. The shock within h / 5: a shock speed 0.6% off fails it
  // (gamma 2% off moves the shock 0.19 h); the contact, smeared by its start from the particles'
  // kernel-wide density step, within h / 2.
  const double x_shock = crossing(s, contact + h, 0.5 * (rho_star_r + kRight.rho));
  const double x_contact = crossing(s, tail + h, 0.5 * (rho_star_l + rho_star_r));
  BOOST_TEST_MESSAGE(fmt::format("shock at {:.5f} (exact {:.5f}), contact at {:.5f} (exact {:.5f}), h = {}", x_shock, shock, x_contact, contact, h));
  BOOST_TEST(std::abs(x_shock - shock) < 0.2 * h);
  BOOST_TEST(std::abs(x_contact - contact) < 0.5 * h);

  // The plateaus a kernel range from their waves. Each wave's own relation holds whatever the
  // other side does: behind the shock the Rankine-Hugoniot velocity of the plateau's pressure,
  // u = (p - p_R) sqrt(A / (p + B)) (Toro Eq. 4.21); behind the rarefaction the Riemann invariant
  // u = 2 c_L / (gamma - 1) (1 - (p / p_L)^((gamma - 1) / (2 gamma))) (Eq. 4.26). Measured 0.15%
  // and 0.67% (the left plateau's pressure carries the lattice error below); bounds 0.5% and 1%.
  const double pl = mean_over(s, s.p, tail + h, contact - h), pr = mean_over(s, s.p, contact + h, shock - h);
  const double ul = mean_over(s, s.u, tail + h, contact - h), ur = mean_over(s, s.u, contact + h, shock - h);
  const double u_shock = wave(pr, kRight).first, u_fan = -wave(pl, kLeft).first;
  BOOST_TEST_MESSAGE(fmt::format("plateaus: left p {:.5f} u {:.5f} (fan {:.5f}), right p {:.5f} u {:.5f} (shock {:.5f}); exact p* {:.5f} u* {:.5f}", pl, ul,
                                 u_fan, pr, ur, u_shock, ps, us));
  BOOST_TEST(std::abs(ur / u_shock - 1.0) < 0.005);
  BOOST_TEST(std::abs(ul / u_fan - 1.0) < 0.01);

  // The plateaus against the exact star state itself, p*, u*, rho*_L and rho*_R, within 2% (the
  // benchmark's usual bound): the contact's lattice jump below (1.8% in p) splits about p*, and
  // the plateaus' velocities and densities follow each side's pressure through its wave's
  // relation. Measured: p +0.87% and -0.92%, u +0.005% and -0.79%, rho*_L +0.35%, rho*_R -0.88%.
  const double rl = mean_over(s, s.rho, tail + h, contact - h), rr = mean_over(s, s.rho, contact + h, shock - h);
  BOOST_TEST_MESSAGE(fmt::format("plateau densities: left {:.5f} (exact {:.5f}), right {:.5f} (exact {:.5f})", rl, rho_star_l, rr, rho_star_r));
  for (const double pressure : {pl, pr}) BOOST_TEST(std::abs(pressure / ps - 1.0) < 0.02);
  for (const double velocity : {ul, ur}) BOOST_TEST(std::abs(velocity / us - 1.0) < 0.02);
  BOOST_TEST(std::abs(rl / rho_star_l - 1.0) < 0.02);
  BOOST_TEST(std::abs(rr / rho_star_r - 1.0) < 0.02);

  // The contact's pressure jump. A uniform lattice passes on its pressure times the kernel's
  // lattice sum at its spacing; the thinned left gas (spacing dx rho_L / rho*_L, 3.4 to a kernel
  // range) and the compressed right gas (17 to a range) have different sums, and their plateaus
  // settle where they pass on the same force: p_L / p_R = F_R / F_L. Predicted 1.01807, measured
  // 1.01808; within 0.2%, a tenth of the jump itself (the prediction leaves out the summation
  // density's own lattice error, 0.1% at that spacing, and the spacing's variation across the
  // plateau).
  const double dx = 0.00125;
  const double predicted = lattice_force_factor(h, dx * kRight.rho / rho_star_r) / lattice_force_factor(h, dx * kLeft.rho / rho_star_l);
  BOOST_TEST_MESSAGE(fmt::format("contact pressure ratio {:.5f}, lattice prediction {:.5f}", pl / pr, predicted));
  BOOST_TEST(std::abs(pl / pr / predicted - 1.0) < 0.002);

  // No blip: from the rarefaction's tail to the shock (2 h from each) the pressure stays within
  // 3% of its plateaus (measured -2.1% and +1.4%). Without the artificial conductivity the
  // contact's pressure dips 17% and peaks 10%.
  double lowest = HUGE_VAL, highest = 0.0;
  for (std::size_t k = 0; k < s.x.size(); ++k)
    if (s.x[k] > tail + 2 * h && s.x[k] < shock - 2 * h) lowest = std::min(lowest, s.p[k]), highest = std::max(highest, s.p[k]);
  BOOST_TEST(lowest > 0.97 * std::min(pl, pr));
  BOOST_TEST(highest < 1.03 * std::max(pl, pr));
}

// The L1 density error falls with resolution: smeared discontinuities cost in proportion to the
// kernel range, first order, less the contact's lattice offset, which a fixed ratio of range to
// spacing does not refine away. Measured: 0.00903 at half the shipped resolution, 0.00496 as
// shipped (order 0.86); required: order above 0.6 and the shipped error below 0.006.
BOOST_AUTO_TEST_CASE(the_l1_error_falls_with_resolution) {
  const double coarse = l1_density(run_tube(0.5)), shipped = l1_density(run_tube(1.0));
  BOOST_TEST_MESSAGE(fmt::format("L1 density error: {:.5f} at half resolution, {:.5f} as shipped, order {:.2f}", coarse, shipped,
                                 std::log2(coarse / shipped)));
  BOOST_TEST(std::log2(coarse / shipped) > 0.6);
  BOOST_TEST(shipped < 0.006);
}
