// The adaptive time step (run.hpp's AdaptiveStep; integrator.adaptive in a case): each step is the
// least of the stage's dt, the CFL step courant h / max (c + |v|), the force step
// force sqrt(h / max |a|) and the diffusion step diffusion h^2 / max (nu, D_T). Checked on a
// periodic Tait fluid falling freely as a whole, whose state is known exactly at every time: the
// density stays rho0 (no particle moves relative to another), so c = c0; every particle has
// v = g t and a = g. Each limit is made the binding one in turn, and the run's dt column must be
// the formula's value at every thermo row to round-off. Also: the rows land on their times and
// the stage on its end exactly, a step below min_dt stops the run, and what an adaptive step
// cannot follow is refused.
#define BOOST_TEST_MODULE adaptive_step
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <cmath>
#include <string>

#include <fmt/format.h>

#include "support.hpp"

using namespace spam;

namespace {

// A 12 x 12 square lattice of Tait liquid (c0 = 10 at rho0 = 1, continuity density starting at
// rho0), Wendland's kernel of range h = 3, in a periodic box, falling under gravity g; shear and
// bulk viscosity as given; the leapfrog with longest step dt_max; thermo rows every 0.5.
std::string falling_fluid(double g, double shear, double bulk, double dt_max, double duration, const std::string& adaptive) {
  return fmt::format(R"(
[particles]
lattice = "square"
columns = 12
rows = 12
spacing = 1.0
[box]
periodic = [true, true]
lo = [0.0, 0.0]
hi = [12.0, 12.0]
[[terms]]
type = "spam"
kernel = "wendland_c2"
h = 3.0
density = "continuity"
[terms.eos]
type = "tait"
rho0 = 1.0
c0 = 10.0
gamma = 7.0
[terms.viscosity]
shear = {}
bulk = {}
[terms.gravity]
acceleration = [0.0, -{}]
[[initial]]
type = "field"
name = "density"
value = 1.0
[integrator]
type = "leapfrog"
dt = {}
[integrator.adaptive]
{}
[[stages]]
name = "fall"
duration = {}
thermo_interval = 0.5
)",
                     shear, bulk, g, dt_max, adaptive, duration);
}

constexpr double h = 3.0, c0 = 10.0;
// The defaults: Morris, Fox & Zhu's 0.25 h_s / c, 0.25 sqrt(h_s / f) and 0.125 h_s^2 / nu for the
// smoothing length h_s = h / 2.
const double courant = 0.125, force = 0.25 / std::sqrt(2.0), diffusion = 0.125 / 4.0;

// Runs the falling fluid and checks every row: its time on the 0.5 grid, and its dt column
// against `expected(t)` (the next step the flow allows at time t) within 1e-12 relative (the
// rates carry the round-off of a few sums over neighbours; the density stays 1 to about 1e-15).
template <class Expected>
void check_steps(const std::string& name, const std::string& text, double g, double duration, Expected expected) {
  Simulation<2> sim = test::case_from_text<2>(name, text);
  test::ThermoRows<2> rows;
  BOOST_REQUIRE_EQUAL(run(sim, rows).exit, "completed");
  BOOST_REQUIRE_EQUAL(rows.rows.size(), std::size_t(duration / 0.5) + 1);
  for (std::size_t k = 0; k < rows.rows.size(); ++k) {
    const double t = rows.rows[k].time;
    BOOST_TEST(t == 0.5 * double(k));  // landed on exactly
    BOOST_TEST(rows.at(k, "dt") == expected(t), boost::test_tools::tolerance(1e-12));
  }
  BOOST_TEST(sim.time == duration);
  // Free fall is exact for the leapfrog (a constant acceleration): v = g t to round-off.
  for (Eigen::Index i = 0; i < sim.state.v().cols(); ++i) BOOST_TEST(sim.state.v()(1, i) == -g * duration, boost::test_tools::tolerance(1e-12));
}

}  // namespace

// The CFL step binds: courant h / (c0 + g t), shrinking as the fluid speeds up (g = 1: from
// 0.0375 to 0.0288 at t = 3).
BOOST_AUTO_TEST_CASE(the_cfl_step_follows_the_sound_speed_and_the_flow) {
  const double g = 1.0;
  check_steps("adaptive-cfl", falling_fluid(g, 0.0, 0.0, 1.0, 3.0, ""), g, 3.0, [&](double t) { return courant * h / (c0 + g * t); });
}

// The force step binds: g = 200 gives force sqrt(h / g) = 0.0217 against the CFL step's 0.0375
// at the start; the CFL step, shrinking as the fluid speeds up, takes over at g t = 7.3 (t =
// 0.037), and binds at the row of t = 0.5.
BOOST_AUTO_TEST_CASE(the_force_step_follows_the_acceleration) {
  const double g = 200.0;
  check_steps("adaptive-force", falling_fluid(g, 0.0, 0.0, 1.0, 0.5, ""), g, 0.5, [&](double t) {
    return std::min(force * std::sqrt(h / g), courant * h / (c0 + g * t));
  });
}

// The diffusion step binds: in 2D the longitudinal mode diffuses with (zeta + eta) / rho, the
// shear mode with eta / rho; eta = 20, zeta = 10 gives diffusion h^2 / 30 = 0.0094 (0.0141 were
// the bulk viscosity left out). A dt_max of 0.008 then binds in its turn.
BOOST_AUTO_TEST_CASE(the_diffusion_step_follows_the_faster_viscous_mode) {
  check_steps("adaptive-diffusion", falling_fluid(0.01, 20.0, 10.0, 1.0, 1.0, ""), 0.01, 1.0, [](double) { return diffusion * h * h / 30.0; });
  check_steps("adaptive-diffusion-shear", falling_fluid(0.01, 30.0, 0.0, 1.0, 1.0, ""), 0.01, 1.0, [](double) { return diffusion * h * h / 30.0; });
  check_steps("adaptive-longest", falling_fluid(0.01, 20.0, 10.0, 0.008, 1.0, ""), 0.01, 1.0, [](double) { return 0.008; });
}

// The coefficients are the case's: courant = 0.05 gives 0.05 h / (c0 + g t).
BOOST_AUTO_TEST_CASE(the_coefficients_are_the_cases) {
  check_steps("adaptive-courant", falling_fluid(1.0, 0.0, 0.0, 1.0, 1.0, "courant = 0.05"), 1.0, 1.0, [](double t) { return 0.05 * h / (c0 + t); });
}

// A stage whose length is no whole number of steps ends on its end exactly, its rows on theirs:
// a step that would overshoot is cut, and one that would leave a sliver of less than a step is
// halved (two equal steps instead).
BOOST_AUTO_TEST_CASE(an_adaptive_stage_lands_on_its_rows_and_its_end) {
  Simulation<2> sim = test::case_from_text<2>("adaptive-landing", falling_fluid(1.0, 0.0, 0.0, 1.0, 1.23456789, ""));
  test::ThermoRows<2> rows;
  BOOST_REQUIRE_EQUAL(run(sim, rows).exit, "completed");
  BOOST_REQUIRE_EQUAL(rows.rows.size(), 4u);  // 0, 0.5, 1 and the end
  BOOST_TEST(rows.rows[2].time == 1.0);
  BOOST_TEST(rows.rows[3].time == 1.23456789);
  // The steps lie between 0.375 / 11.235 = 0.0334 and 0.0375: at least 33 of them, and at most
  // 37 whole ones and one more at each of the three cuts (a cut step, or a halved pair).
  BOOST_TEST(sim.step >= 33u);
  BOOST_TEST(sim.step <= 40u);
}

// A step below min_dt stops the run: with min_dt = 0.03 the CFL step 0.375 / (10 + t) falls below
// it at t = 2.5; the run stops at the first step that starts past that time, within one step.
BOOST_AUTO_TEST_CASE(a_step_below_min_dt_stops_the_run) {
  Simulation<2> sim = test::case_from_text<2>("adaptive-min", falling_fluid(1.0, 0.0, 0.0, 1.0, 5.0, "min_dt = 0.03"));
  test::ThermoRows<2> rows;
  const RunResult r = run(sim, rows);
  BOOST_REQUIRE(r.stop);
  BOOST_TEST(r.stop->reason.find("below integrator.adaptive.min_dt = 0.03") != std::string::npos, r.stop->reason);
  BOOST_TEST(sim.time >= 2.5 - 1e-9);  // (at t = 2.5 the step is 0.03 to round-off)
  BOOST_TEST(sim.time <= 2.5 + 0.03 + 1e-12);  // one step of 0.03 at most past it
}

// What an adaptive step cannot follow is refused at load, naming the key.
BOOST_AUTO_TEST_CASE(what_cannot_follow_an_adaptive_step_is_refused) {
  const auto refused = [](const std::string& text, const std::string& expected) {
    try {
      test::case_from_text<2>("adaptive-refused", text);
      BOOST_ERROR("accepted: " + expected);
    } catch (const ConfigError& e) {
      BOOST_TEST(std::string(e.what()).find(expected) != std::string::npos, e.what());
    }
  };
  std::string text = falling_fluid(1.0, 0.0, 0.0, 1.0, 1.0, "");
  const auto with = [&](const std::string& from, const std::string& to) {
    std::string t = text;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  refused(with("type = \"leapfrog\"", "type = \"gear\""), "an adaptive step needs a one-step method, leapfrog or rk4; gear's history");
  refused(with("[integrator.adaptive]\n", "[integrator.adaptive]\ncourant = 0.3\n"), "expected at most limits.max_courant = 0.25");
  refused(with("[integrator.adaptive]\n", "[integrator.adaptive]\nmin_dt = 2.0\n"), "expected below integrator.dt = 1");
  refused(text + "[[diagnostics]]\ntype = \"profile\"\nquantity = \"density\"\naxis = 1\nbin_width = 3.0\n",
          "profile samples every so many steps");
}
