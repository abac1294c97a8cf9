// The elastic-plastic solid (materials/solid.hpp, the spam term's [terms.solid]) and the rigid
// ball (boundaries/ball.hpp): the material model against exact solutions, the standing elastic
// wave (cases/elastic-wave) against its exact frequency with the order of convergence in the
// particle spacing, and the plate penetration (cases/plate-penetration, Fig. 14): its energy
// accounting and the ball's residual velocity under refinement.
#define BOOST_TEST_MODULE solid
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <filesystem>
#include <numbers>

#include <fmt/format.h>

#include "spam/app/case_loader.hpp"
#include "spam/materials/solid.hpp"
#include "support.hpp"

using namespace spam;
namespace fs = std::filesystem;
using Tensor = Eigen::Matrix2d;

namespace {

materials::ElasticPlastic steel_like(double yield = HUGE_VAL, double hardening = 0.0) {
  materials::ElasticPlastic m;
  m.shear_modulus = 0.5;
  m.yield_stress = yield;
  m.hardening = hardening;
  return m;
}

// RK4 on dS/dt = jaumann_rate(S, L) with a constant L.
Tensor integrate(const materials::ElasticPlastic& m, Tensor S, const Tensor& L, double t, int steps) {
  const double h = t / steps;
  const auto f = [&](const Tensor& s) { return materials::jaumann_rate<2>(m, s, L); };
  for (int k = 0; k < steps; ++k) {
    const Tensor k1 = f(S), k2 = f(S + 0.5 * h * k1), k3 = f(S + 0.5 * h * k2), k4 = f(S + h * k3);
    S += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return S;
}

struct Rows : Observer<2> {
  std::vector<std::string> names;
  std::vector<ThermoRow> rows;
  void columns(const std::vector<std::string>& c) override { names = c; }
  void thermo(const ThermoRow& r) override { rows.push_back(r); }
  double at(std::size_t row, const std::string& n) const {
    return rows.at(row).extra.at(std::size_t(std::find(names.begin(), names.end(), n) - names.begin()));
  }
};

// A run of a case file with overrides, in memory: its thermo rows and its diagnostics' results.
struct Run {
  Rows rows;
  std::vector<std::pair<std::string, double>> results;
  double result(const std::string& n) const {
    for (const auto& [k, v] : results)
      if (k == n) return v;
    BOOST_FAIL("no result " << n);
    return 0.0;
  }
};
Run run_file(const std::string& file, const std::vector<std::string>& overrides) {
  Simulation<2> sim = app::build_simulation<2>(app::load_case(fs::path(SPAM_SOURCE_DIR) / file, overrides).root());
  Run r;
  BOOST_REQUIRE(run(sim, r.rows).exit == "completed");
  for (const auto& d : sim.diagnostics)
    for (const auto& x : d->results()) r.results.push_back(x);
  return r;
}

// Overrides that scale a lattice case to spacing a (the kernel range, skin and time step with
// it, mass a^2 so that the density stays 1): `columns` x `rows` at spacing 1 becomes their
// multiples, the lattice starting at `origin` + a / 2.
std::vector<std::string> at_spacing(double a, double columns, double rows, double x0, double y0, double dt) {
  return {fmt::format("particles.columns={}", std::lround(columns / a)), fmt::format("particles.rows={}", std::lround(rows / a)),
          fmt::format("particles.spacing={}", a), fmt::format("particles.origin=[{},{}]", x0 + a / 2, y0 + a / 2),
          fmt::format("particles.mass={}", a * a), fmt::format("terms.0.h={}", 3 * a), fmt::format("neighbour.skin={}", 0.3 * a),
          fmt::format("integrator.dt={}", dt * a)};
}

}  // namespace

// Objectivity: in a rigid rotation (L antisymmetric, no strain rate) the Jaumann rate turns S
// with the body, S(t) = Q S0 Q^T, Q the rotation by omega t. RK4 with 1000 steps over a quarter
// turn: its truncation error, (omega h)^5 / 120 ~ 1e-16 a step, is below the round-off of 1000
// steps (1.1e-12 measured); 5e-12 allowed, where a rate that is not objective errs by O(S0).
BOOST_AUTO_TEST_CASE(jaumann_rate_turns_the_stress_with_a_rigid_rotation) {
  const double omega = 0.7, t = std::numbers::pi / 2 / omega;
  Tensor L;
  L << 0.0, -omega, omega, 0.0;  // v = omega (-y, x)
  Tensor S0;
  S0 << 0.3, 0.1, 0.1, -0.3;
  const Tensor S = integrate(steel_like(), S0, L, t, 1000);
  const Tensor Q = Eigen::Rotation2Dd(omega * t).toRotationMatrix();
  BOOST_TEST((S - Q * S0 * Q.transpose()).norm() < 5e-12);
}

// Pure strain rate: dS/dt = 2 G (eps - tr(eps)/2 I), traceless. Uniaxial L = diag(1, 0): rate
// G diag(1, -1); pure shear: 2 G eps. Exact to round-off.
BOOST_AUTO_TEST_CASE(jaumann_rate_of_a_strain_rate_is_the_shear_modulus_law) {
  const auto m = steel_like();
  Tensor L = Tensor::Zero();
  L(0, 0) = 1.0;
  BOOST_TEST((materials::jaumann_rate<2>(m, Tensor::Zero(), L) - Tensor(Eigen::Vector2d(0.5, -0.5).asDiagonal())).norm() < 1e-15);
  L << 0.0, 0.2, 0.2, 0.0;
  BOOST_TEST((materials::jaumann_rate<2>(m, Tensor::Zero(), L) - 2 * 0.5 * L).norm() < 1e-15);
}

// Pure shear at strain-rate eps_xy = e, in increments with a radial return after each: elastic
// sigma_eq = 3 G eps_eq (eps_eq = 2 e t / sqrt 3) up to the yield stress, then the slope
// d sigma_eq / d eps_eq = 3 G H / (3 G + H) (perfect plasticity: flat), and the plastic strain
// grows as (eps_eq - Y / 3G) 3 G / (3 G + H). Radial return is exact for this proportional path:
// round-off tolerances. The returned energy is what the yield surface cuts off.
BOOST_AUTO_TEST_CASE(radial_return_follows_the_yield_surface) {
  for (const double H : {0.0, 0.2}) {
    const auto m = steel_like(0.05, H);
    const double G = m.shear_modulus, e = 1e-3;
    Tensor L;
    L << 0.0, e, e, 0.0;
    Tensor S = Tensor::Zero();
    double eps_p = 0.0, dissipated = 0.0;
    for (int k = 1; k <= 400; ++k) {
      S += materials::jaumann_rate<2>(m, S, L);  // one unit of time: forward Euler is exact here (no rotation)
      const Tensor trial = S;
      const double cut = materials::radial_return<2>(m, S, eps_p);
      dissipated += cut;
      BOOST_TEST(std::abs(cut - (materials::shear_energy_density<2>(m, trial) - materials::shear_energy_density<2>(m, S))) < 1e-15);
      const double eps_eq = 2.0 * e * k / std::sqrt(3.0), yield_strain = m.yield_stress / (3 * G);
      const double expected = eps_eq <= yield_strain ? 3 * G * eps_eq : m.yield_stress + 3 * G * H / (3 * G + H) * (eps_eq - yield_strain);
      BOOST_TEST(std::abs(materials::equivalent_stress<2>(S) - expected) < 1e-14);
      BOOST_TEST(std::abs(eps_p - std::max(0.0, eps_eq - yield_strain) * 3 * G / (3 * G + H)) < 1e-14);
      BOOST_TEST(std::abs(S.trace()) < 1e-16);
    }
    BOOST_TEST(dissipated > 0.0);
  }
}

// The failure criteria: largest principal stress of -P I + S (tension positive), plastic strain
// and plastic work thresholds.
BOOST_AUTO_TEST_CASE(failure_criteria) {
  Tensor S;
  S << 0.0, 0.1, 0.1, 0.0;  // principal values +-0.1
  using C = materials::Failure::Criterion;
  BOOST_TEST(std::abs(materials::largest_principal_stress<2>(-0.05, S) - 0.15) < 1e-15);
  BOOST_TEST(materials::fails<2>({C::stress, 0.14}, -0.05, S, 0.0, 0.0));
  BOOST_TEST(!materials::fails<2>({C::stress, 0.16}, -0.05, S, 0.0, 0.0));
  BOOST_TEST(!materials::fails<2>({C::stress, 0.0}, 0.2, S, 0.0, 0.0));  // compressed: no failure
  BOOST_TEST(materials::fails<2>({C::strain, 0.5}, 0.0, S, 0.6, 0.0));
  BOOST_TEST(!materials::fails<2>({C::strain, 0.5}, 0.0, S, 0.4, 1.0));
  BOOST_TEST(materials::fails<2>({C::energy, 0.01}, 0.0, S, 0.0, 0.02));
}

// cases/elastic-wave: the standing longitudinal wave's frequency against the exact omega_L =
// k sqrt((K + G) / rho0) = 0.192382 (K = rho0 P'(rho0) = 1, G = 0.5, rho0 = 1 with the
// continuity density), at spacings a = 1, 1/2, 1/4 (h = 3a, dt = 0.2 a; 50 time units, three
// zero crossings). Measured errors -0.90%, -0.16%, +0.02%: the differences shrink by 3.98,
// second order in a, towards a limit 0.08% above exact (the remaining time-step and crossing
// interpolation error). Allowed: errors shrinking, the observed order within 1.5 - 2.5, the
// limit within 0.2% of exact. The transverse wave (omega_T = k sqrt(G / rho0) = 0.111072) at
// a = 1 within 1.5% (measured -0.90%). The solid's energy, kinetic + volumetric + shear, is
// conserved to 1e-5 of itself (measured 3e-7: RK4 at dt c_L / h = 0.08 and the hypoelastic
// model's second-order mismatch).
BOOST_AUTO_TEST_CASE(elastic_wave_converges_to_its_exact_frequency) {
  const double k = 2 * std::numbers::pi / 40, rho0 = 1.0, K = 1.0, G = 0.5;
  const double exact_l = k * std::sqrt((K + G) / rho0), exact_t = k * std::sqrt(G / rho0);
  std::vector<double> omega;
  for (const double a : {1.0, 0.5, 0.25}) {
    auto o = at_spacing(a, 40, 10, 0.0, 0.0, 0.2);
    o.push_back("stages.0.duration=50");
    const Run r = run_file("cases/elastic-wave/case.toml", o);
    omega.push_back(r.result("mode_angular_frequency"));
    const auto& rows = r.rows.rows;
    double drift = 0.0;
    for (const auto& row : rows) drift = std::max(drift, std::abs(row.total() - rows.front().total()));
    BOOST_TEST_MESSAGE(fmt::format("a = {}: omega_L = {:.6f} (exact {:.6f}, error {:+.3f}%), energy drift {:.2e}", a, omega.back(), exact_l,
                                   100 * (omega.back() / exact_l - 1), drift / rows.front().total()));
    BOOST_TEST(drift < 1e-5 * rows.front().total());
  }
  const double order = std::log2((omega[1] - omega[0]) / (omega[2] - omega[1]));
  const double limit = omega[2] + (omega[2] - omega[1]) / (std::pow(2.0, order) - 1.0);
  BOOST_TEST_MESSAGE(fmt::format("order {:.2f}, limit {:.6f} ({:+.3f}%)", order, limit, 100 * (limit / exact_l - 1)));
  BOOST_TEST(std::abs(omega[1] - exact_l) < std::abs(omega[0] - exact_l));
  BOOST_TEST(std::abs(omega[2] - exact_l) < std::abs(omega[1] - exact_l));
  BOOST_TEST(order > 1.5);
  BOOST_TEST(order < 2.5);
  BOOST_TEST(std::abs(limit / exact_l - 1) < 0.002);

  const Run t = run_file("cases/elastic-wave/transverse.toml", {"stages.0.duration=100"});
  BOOST_TEST_MESSAGE(fmt::format("omega_T = {:.6f} (exact {:.6f}, error {:+.3f}%)", t.result("mode_angular_frequency"), exact_t,
                                 100 * (t.result("mode_angular_frequency") / exact_t - 1)));
  BOOST_TEST(std::abs(t.result("mode_angular_frequency") / exact_t - 1) < 0.015);
}

// cases/plate-penetration (Fig. 14) at its 1200 particles, 20 time units: the energy accounting
// closes. kinetic (particles and ball) + volumetric + shear + plastic work + failure energy +
// the artificial viscosity's heat + the ball's potential is conserved to 1e-4 of the ball's
// initial kinetic energy 600 (measured 5.9e-5 at dt = 0.05, 5.7e-5 at 0.025, 5.4e-5 at 0.0125:
// not the integrator's error but the hypoelastic (Jaumann) model's, which derives from no
// stored energy: the shear energy S:S / 4G per volume changes with the volume at a rate,
// second order in S / G, that the stress power does not supply). Momentum (particles and ball)
// is exact: no external force acts, every pair term is antisymmetric.
BOOST_AUTO_TEST_CASE(plate_penetration_energy_accounting_closes) {
  Simulation<2> sim = app::build_simulation<2>(app::load_case(fs::path(SPAM_SOURCE_DIR) / "cases/plate-penetration/case.toml", {}).root());
  Rows r;
  const auto momentum = [&] {
    Eigen::Vector2d p = sim.state.v().rowwise().sum() * sim.system.mass();
    const auto g = sim.state.globals();
    return Eigen::Vector2d(p + 300.0 * Eigen::Vector2d(g[sim.state.global_index("ball_vx")], g[sim.state.global_index("ball_vy")]));
  };
  const Eigen::Vector2d p0 = momentum();
  BOOST_REQUIRE(run(sim, r).exit == "completed");
  const double ball_energy = 0.5 * 300.0 * 4.0, e0 = r.at(0, "conserved_energy");
  double worst = 0.0;
  for (std::size_t k = 0; k < r.rows.size(); ++k) worst = std::max(worst, std::abs(r.at(k, "conserved_energy") - e0));
  const std::size_t last = r.rows.size() - 1;
  BOOST_TEST_MESSAGE(fmt::format("energy closure {:.2e} of the ball's energy; plastic {:.3f}, failure {:.3f}, heat {:.3f}, damaged {:.3f}, "
                                 "ball speed {:.4f}; momentum change {:.2e}",
                                 worst / ball_energy, r.at(last, "plastic_work"), r.at(last, "failure_energy"), r.at(last, "heat"),
                                 r.at(last, "damaged_fraction"), -r.at(last, "ball_vy"), (momentum() - p0).norm()));
  BOOST_TEST(worst < 1e-4 * ball_energy);
  BOOST_TEST((momentum() - p0).norm() < 1e-9 * 600.0);
  // Every sink took part: the plate yielded, failed and was shocked, and the ball went through.
  BOOST_TEST(r.at(last, "plastic_work") > 1.0);
  BOOST_TEST(r.at(last, "failure_energy") > 0.1);
  BOOST_TEST(r.at(last, "damaged_fraction") > 0.05);
  BOOST_TEST(r.at(last, "ball_y") < -10.0);
}

// The ball's residual speed under refinement, a = 1, 1/2, 1/4 (h = 3a; the ball's contact range
// sigma = a and strength epsilon = 20 a^2 with the particle mass), on the plate's central 60
// units (the ball is through and its speed steady by t = 8, before waves from the plate's ends,
// 30 units away at c_L = 1.22, return) for 10 time units. Measured 1.5673, 1.6039, 1.6223 on the
// full plate: differences 0.037 and 0.018, first order (the artificial viscosity and the contact
// range are first order in a), extrapolating to 1.64. Allowed: the difference at least halving
// less a third (ratio > 1.5), the speeds within 0.1 of each other.
BOOST_AUTO_TEST_CASE(plate_penetration_residual_speed_converges) {
  std::vector<double> speed;
  for (const double a : {1.0, 0.5, 0.25}) {
    auto o = at_spacing(a, 60, 10, -30.0, -5.0, 0.05);
    for (const auto& s : {fmt::format("terms.1.sigma={}", a), fmt::format("terms.1.epsilon={}", 20 * a * a), std::string("stages.0.duration=10")})
      o.push_back(s);
    const Run r = run_file("cases/plate-penetration/case.toml", o);
    speed.push_back(-r.rows.at(r.rows.rows.size() - 1, "ball_vy"));
    BOOST_TEST_MESSAGE(fmt::format("a = {}: residual speed {:.4f}", a, speed.back()));
  }
  const double ratio = (speed[1] - speed[0]) / (speed[2] - speed[1]);
  BOOST_TEST_MESSAGE(fmt::format("difference ratio {:.3f} (order {:.2f}), extrapolated {:.4f}", ratio, std::log2(ratio),
                                 speed[2] + (speed[2] - speed[1]) / (ratio - 1)));
  BOOST_TEST(ratio > 1.5);
  BOOST_TEST(std::abs(speed[2] - speed[0]) < 0.1);
}
