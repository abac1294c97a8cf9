// cases/nose-hoover-oscillator (Sec. II, Eqs. 6-7, 16): the kinetic and configurational forms
// map onto each other, the Poincare section is consistent, the conserved quantity holds, and the
// largest Lyapunov exponent is positive in the chaotic sea and vanishes on a torus.
#define BOOST_TEST_MODULE nose_hoover_oscillator
#include <boost/test/unit_test.hpp>

#include <array>
#include <cmath>
#include <vector>

#include <fmt/format.h>

#include "spam/app/case_loader.hpp"

using namespace spam;

namespace {

const std::string kDir = std::string(SPAM_SOURCE_DIR) + "/cases/nose-hoover-oscillator/";

Simulation<1> load(const std::string& file, std::vector<std::string> sets) {
  return app::build_simulation<1>(app::load_case(kDir + file, sets).root());
}

struct Phase {
  double q, p, zeta;
};
Phase phase(const Simulation<1>& s) { return {s.state.x()(0, 0), s.state.v()(0, 0), s.state.globals()[0]}; }

class Recorder final : public Observer<1> {
 public:
  void thermo(const ThermoRow& r) override { rows.push_back(r); }
  std::vector<ThermoRow> rows;
};

double result(const Simulation<1>& s, const std::string& key) {
  for (const auto& d : s.diagnostics)
    for (const auto& [k, v] : d->results())
      if (k == key) return v;
  BOOST_FAIL("no result " << key);
  return 0.0;
}

}  // namespace

// Eq. 7: if (q, p, zeta)(t) solves the kinetic equations, (-p, -q, -zeta)(-t) solves the
// configurational ones. Run the kinetic form from (0, 5, 0) for T = 10 to (q1, p1, zeta1); the
// configurational form started at (-p1, -q1, -zeta1) must reach (-5, 0, 0) after T. RK4 at
// dt = 0.001 errs by ~1e-12 per unit time and the chaos (lambda ~ 0.015) barely amplifies it
// over T = 10, so 1e-8 is a safe tolerance that any wrong sign or term would miss by O(1).
BOOST_AUTO_TEST_CASE(the_map_of_eq7_carries_one_trajectory_onto_the_other) {
  const std::vector<std::string> common{"integrator.dt=0.001", "stages.0.duration=10", "stages.0.thermo_interval=10",
                                        "stages.0.frame_interval=10"};
  Simulation<1> kinetic = load("case.toml", common);
  Observer<1> none;
  BOOST_REQUIRE(run(kinetic, none).exit == "completed");
  const Phase end = phase(kinetic);
  BOOST_TEST_MESSAGE(fmt::format("kinetic (0, 5, 0) -> ({}, {}, {})", end.q, end.p, end.zeta));

  std::vector<std::string> sets = common;
  sets.push_back(fmt::format("initial.0.value=[{}]", -end.p));  // displacement: Q = -p1
  sets.push_back(fmt::format("initial.1.value=[{}]", -end.q));  // velocity: P = -q1
  sets.push_back(fmt::format("initial.2.value={}", -end.zeta));  // Z = -zeta1
  Simulation<1> config = load("configurational.toml", sets);
  BOOST_REQUIRE(run(config, none).exit == "completed");
  const Phase back = phase(config);
  BOOST_TEST_MESSAGE(fmt::format("configurational -> ({}, {}, {})", back.q, back.p, back.zeta));
  BOOST_TEST(std::abs(back.q + 5.0) < 1e-8);
  BOOST_TEST(std::abs(back.p) < 1e-8);
  BOOST_TEST(std::abs(back.zeta) < 1e-8);
}

// The Nose-Hoover oscillator conserves E + T s + zeta^2 / 2 (s' = zeta): RK4 at dt = 0.005 over
// 1000 time units keeps it to ~1e-8 relative (measured 3.4e-9); 1e-6 allows for the chaotic
// excursions without hiding a wrong reservoir (which would be off by O(1)).
BOOST_AUTO_TEST_CASE(the_extended_energy_is_conserved) {
  Simulation<1> s = load("case.toml", {"stages.0.duration=1000", "stages.0.thermo_interval=10"});
  Recorder r;
  BOOST_REQUIRE(run(s, r).exit == "completed");
  const double h0 = r.rows.front().extra[0];
  double worst = 0.0, total_swing = 0.0;
  for (const auto& row : r.rows) {
    worst = std::max(worst, std::abs(row.extra[0] - h0) / h0);
    total_swing = std::max(total_swing, std::abs(row.total() - r.rows.front().total()));
  }
  BOOST_TEST_MESSAGE("largest relative change of the extended energy " << worst);
  BOOST_TEST(worst < 1e-6);
  BOOST_TEST(total_swing > 1.0);  // the oscillator's own energy is not conserved
}

// The section's points lie on zeta = 0, and crossings alternate: zeta' = p^2 - T is positive at
// an upward crossing and negative at a downward one, so p^2 - 1 alternates in sign.
BOOST_AUTO_TEST_CASE(the_poincare_section_is_consistent) {
  Simulation<1> s = load("case.toml", {"stages.0.duration=500", "stages.0.thermo_interval=10"});
  Observer<1> none;
  BOOST_REQUIRE(run(s, none).exit == "completed");
  const auto tables = s.diagnostics[0]->tables();
  BOOST_REQUIRE(tables.size() == 1u);
  const Table& t = tables[0];
  BOOST_TEST(t.file == "poincare.csv");
  BOOST_REQUIRE(t.rows.size() > 50u);
  BOOST_REQUIRE(t.columns[2] == "v");
  BOOST_REQUIRE(t.columns[3] == "zeta");
  for (std::size_t k = 0; k < t.rows.size(); ++k) {
    BOOST_TEST(std::abs(t.rows[k][3]) < 1e-12);
    if (k > 0) BOOST_TEST((t.rows[k][2] * t.rows[k][2] > 1.0) != (t.rows[k - 1][2] * t.rows[k - 1][2] > 1.0));
  }
}

namespace {
// The largest Lyapunov exponent of q' = p, p' = -q - zeta p, zeta' = p^2 - 1 (the case's
// equations, T = 1, tau = 1), computed apart from the code: one tangent vector d' = J d along the
// trajectory, J = [[0, 1, 0], [-1, -zeta, -p], [0, 2p, 0]], by RK4 (dt = 0.005, as the case),
// normalised every unit time. Returns the finite-time exponents of consecutive segments of
// length `segment` from (0, 5, 0).
std::vector<double> tangent_space_exponents(double segment, int segments) {
  using V = std::array<double, 6>;  // q, p, zeta, dq, dp, dzeta
  const auto f = [](const V& y) {
    return V{y[1], -y[0] - y[2] * y[1], y[1] * y[1] - 1.0, y[4], -y[3] - y[2] * y[4] - y[1] * y[5], 2.0 * y[1] * y[4]};
  };
  V y{0.0, 5.0, 0.0, 1.0, 0.0, 0.0};
  const double dt = 0.005;
  const long per_unit = 200, units = std::lround(segment);
  std::vector<double> out;
  for (int k = 0; k < segments; ++k) {
    double growth = 0.0;
    for (long u = 0; u < units; ++u) {
      for (long s = 0; s < per_unit; ++s) {
        V a = f(y), b, c, d, t;
        for (int i = 0; i < 6; ++i) t[i] = y[i] + 0.5 * dt * a[i];
        b = f(t);
        for (int i = 0; i < 6; ++i) t[i] = y[i] + 0.5 * dt * b[i];
        c = f(t);
        for (int i = 0; i < 6; ++i) t[i] = y[i] + dt * c[i];
        d = f(t);
        for (int i = 0; i < 6; ++i) y[i] += dt / 6.0 * (a[i] + 2 * b[i] + 2 * c[i] + d[i]);
      }
      const double norm = std::sqrt(y[3] * y[3] + y[4] * y[4] + y[5] * y[5]);
      growth += std::log(norm);
      for (int i = 3; i < 6; ++i) y[i] /= norm;
    }
    out.push_back(growth / segment);
  }
  return out;
}
}  // namespace

// The largest Lyapunov exponent. In the chaotic sea, from (0, 5, 0), the code's estimate (two
// trajectories 1e-8 apart, renormalised) over t = 2 10^5 against the tangent-space computation
// above over 10^6: the mean of five segments of 2 10^5 and their spread, the finite-time wander
// any estimate of that length carries. The wander is large: the sea holds sticky regions near
// its islands, and 20000-long segments scatter by 0.0035 (25%) about the mean, 2 10^5-long ones
// by about 0.001. Measured: 0.01468 against 0.0141 +- 0.0009 (the tangent space reaches
// 0.01437 over 2 10^6; Posch, Hoover & Vesely, Phys. Rev. A 33, 4253 (1986), give about
// 0.014). Allowed: three spreads. At this length the exponent cannot see a thermostat coupling 10% off
// (zeta' = 1.1 (p^2 - 1): 0.0148 over the first 2 10^5, against 0.0129 at 1.0), only chaos
// against order. From (0, 1, 0), on a torus, the estimate decays like ln(t)/t: below 2e-3 at
// t = 20000.
BOOST_AUTO_TEST_CASE(lyapunov_exponent_separates_chaos_from_tori, *boost::unit_test::label("long")) {
  Observer<1> none;
  Simulation<1> chaotic = load("case.toml", {"stages.0.duration=200000", "stages.0.thermo_interval=10000", "stages.0.frame_interval=200000"});
  BOOST_REQUIRE(run(chaotic, none).exit == "completed");
  const double l = result(chaotic, "lyapunov_exponent");
  const std::vector<double> segments = tangent_space_exponents(200000.0, 5);
  double mean = 0.0, var = 0.0;
  for (const double e : segments) mean += e / double(segments.size());
  for (const double e : segments) var += (e - mean) * (e - mean) / double(segments.size() - 1);
  const double spread = std::sqrt(var);
  BOOST_TEST_MESSAGE("chaotic sea: lambda = " << l << " against the tangent space's " << mean << " +- " << spread);
  BOOST_TEST(std::abs(l - mean) < 3.0 * spread);
  BOOST_TEST(spread < 0.2 * mean);  // the segments resolve the exponent

  Simulation<1> torus = load("case.toml", {"initial.0.value=[1.0]", "stages.0.duration=20000", "stages.0.thermo_interval=1000",
                                           "stages.0.frame_interval=20000"});
  BOOST_REQUIRE(run(torus, none).exit == "completed");
  const double lt = result(torus, "lyapunov_exponent");
  BOOST_TEST_MESSAGE("torus: lambda = " << lt);
  BOOST_TEST(std::abs(lt) < 2e-3);
}

// Gear and Verlet refuse the configurational form, whose dx/dt is not v.
BOOST_AUTO_TEST_CASE(integrators_that_cannot_integrate_the_twin_refuse_it) {
  BOOST_CHECK_THROW(load("configurational.toml", {"integrator.type=gear"}), ConfigError);
  BOOST_CHECK_THROW(load("configurational.toml", {"integrator.type=verlet"}), ConfigError);
  BOOST_CHECK_THROW(load("case.toml", {"integrator.type=verlet"}), ConfigError);  // velocity-dependent
  BOOST_CHECK_NO_THROW(load("case.toml", {"integrator.type=gear"}));
}
