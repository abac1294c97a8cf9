// Bodies of particles whose motion is prescribed (the `moving` term) or held (`fixed`), and
// the load the rest of the model puts on them (the `load` diagnostic). The laws against their
// closed forms; the load on a body held in a liquid at rest against Archimedes' principle.
#define BOOST_TEST_MODULE moving_bodies
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>

#include <fmt/format.h>

#include "spam/app/case_loader.hpp"
#include "support.hpp"

using namespace spam;

namespace {

template <int D>
Simulation<D> build(const std::string& body) {
  return test::case_from_text<D>("moving", body);
}

// A 4 x 2 block moved by `law` (the moving term's keys) with `integrator` for `duration`; its
// start positions by id in x0.
Simulation<2> run_block(const std::string& law, const std::string& integrator, double duration, Columns<2>& x0) {
  Simulation<2> sim = build<2>(fmt::format(R"(
[[particles]]
group = "body"
spacing = 1.0
region = {{ type = "box", lo = [0.0, 0.0], hi = [4.0, 2.0] }}
[[terms]]
type = "moving"
groups = "body"
{}
[integrator]
type = "{}"
dt = 0.1
[[stages]]
name = "run"
duration = {}
thermo_interval = {}
)",
                                           law, integrator, duration, duration));
  x0 = sim.state.x();
  Observer<2> quiet;
  BOOST_REQUIRE(run(sim, quiet).exit == "completed");
  return sim;
}

// The index now of the particle with id i.
Eigen::Index now(const Simulation<2>& sim, Eigen::Index i) {
  const auto& id = sim.system.particles().id;
  return Eigen::Index(std::find(id.begin(), id.end(), i) - id.begin());
}

}  // namespace

// An oscillation moves every particle by A (sin(w t + phi) - sin phi): to the integrator's
// order, RK4 at w dt = 0.06 (error about (w dt)^4 / 120 of A a step, 1e-8 after a period).
BOOST_AUTO_TEST_CASE(an_oscillating_body_follows_its_law) {
  Columns<2> x0;
  const Simulation<2> sim = run_block("motion = \"oscillation\"\namplitude = [0.5, 0.25]\nperiod = 10.0\nphase = 0.3", "rk4", 7.3, x0);
  const double w = 2.0 * std::numbers::pi / 10.0, s = std::sin(w * 7.3 + 0.3) - std::sin(0.3);
  const Vec<2> expected = Vec<2>(0.5, 0.25) * s;
  for (Eigen::Index i = 0; i < x0.cols(); ++i) {
    const Eigen::Index k = now(sim, i);
    BOOST_TEST((sim.state.x().col(k) - x0.col(i) - expected).norm() < 1e-7);
    BOOST_TEST((sim.state.v().col(k) - Vec<2>(0.5, 0.25) * (w * std::cos(w * 7.3 + 0.3))).norm() < 1e-7);
  }
}

// A rotation about c turns the body rigidly: every particle at its radius, turned by omega t.
// The leapfrog (second order) at omega dt = 0.01 over a quarter turn: radius and angle within
// (omega dt)^2 of exact (measured 1e-6 relative).
BOOST_AUTO_TEST_CASE(a_rotating_body_turns_rigidly) {
  Columns<2> x0;
  const Simulation<2> sim = run_block("motion = \"rotation\"\ncentre = [1.0, 3.0]\nomega = 0.1", "leapfrog", 15.7, x0);
  const double turn = 0.1 * 15.7;
  const Vec<2> c(1.0, 3.0);
  for (Eigen::Index i = 0; i < x0.cols(); ++i) {
    const Vec<2> r0 = x0.col(i) - c, r = sim.state.x().col(now(sim, i)) - c;
    const Vec<2> exact(std::cos(turn) * r0.x() - std::sin(turn) * r0.y(), std::sin(turn) * r0.x() + std::cos(turn) * r0.y());
    BOOST_TEST((r - exact).norm() < 1e-4 * r0.norm());
  }
}

// Archimedes: a body held in a liquid at rest feels the weight of the liquid it displaces,
// F = rho g V upward (V = its particles' sites, rho the liquid's density at its depth), no
// sideways force and no torque about its centre. The body is a 4 x 4 block of dynamic boundary
// particles held by `fixed` off the middle of a 20 x 20 tank of mirror walls (so that neither
// force nor torque vanishes by symmetry), the liquid settled with friction and then free; the
// load averaged over the free stage. Measured: 0.64% below rho g V, sideways 1e-4 of it. Bound
// 1.5%: the body's surface lies within one kernel range of its centre; the liquid's compression
// (rho 0.6% above rho0 at the body's depth) is counted in the exact value; a gravity or a
// pressure 2% off fails.
BOOST_AUTO_TEST_CASE(a_held_body_feels_the_weight_of_the_liquid_it_displaces) {
  const double W = 20.0, H = 20.0, g = 0.05, c0 = 10.0;
  const std::string text = fmt::format(R"(
[[particles]]
group = "body"
spacing = 1.0
density = 1.0
region = {{ type = "box", lo = [5.0, 6.0], hi = [9.0, 10.0] }}
[[particles]]
group = "liquid"
spacing = 1.0
density = 1.0
origin = [0.0, 0.0]
region = {{ type = "difference", regions = [ {{ type = "box", lo = [0.0, 0.0], hi = [{W}, {H}] }},
                                           {{ type = "box", lo = [5.0, 6.0], hi = [9.0, 10.0] }} ] }}
[box]
lo = [0.0, 0.0]
hi = [{W}, 30.0]
[[terms]]
type = "spam"
kernel = "wendland_c2"
h = 4.0
density = "continuity"
[terms.eos]
type = "tait"
rho0 = 1.0
c0 = {c0}
gamma = 7.0
[terms.artificial_viscosity]
alpha = 0.1
beta = 0.0
[terms.density_diffusion]
delta = 0.1
[[terms.mirrors]]
normal = [0.0, 1.0]
[[terms.mirrors]]
normal = [1.0, 0.0]
[[terms.mirrors]]
normal = [-1.0, 0.0]
offset = -{W}
[terms.gravity]
acceleration = [0.0, -{g}]
[[terms]]
type = "fixed"
groups = "body"
[[terms]]
type = "friction"
tau = 10.0
groups = "liquid"
stages = "settle"
[[initial]]
type = "field"                   # hydrostatic to first order, body and liquid alike
name = "density"
value = {rho_floor}
gradient = [0.0, {slope}]
[[diagnostics]]
type = "load"
groups = "body"
[neighbour]
skin = 0.5
[integrator]
type = "leapfrog"
dt = 0.05
[[stages]]
name = "settle"
duration = 100.0
thermo_interval = 10.0
[[stages]]
name = "rest"
duration = 100.0
thermo_interval = 2.0
)",
                                       fmt::arg("W", W), fmt::arg("H", H), fmt::arg("g", g), fmt::arg("c0", c0),
                                       fmt::arg("rho_floor", 1.0 + g * H / (c0 * c0)), fmt::arg("slope", -g / (c0 * c0)));
  Simulation<2> sim = build<2>(text);
  struct Watch : Observer<2> {
    std::vector<std::string> names;
    std::vector<double> fx, fy, torque;
    void thermo(const ThermoRow& row) override {
      if (row.time < 101.0) return;
      for (std::size_t k = 0; k < names.size(); ++k) {
        if (names[k] == "body_fx") fx.push_back(row.extra[k]);
        if (names[k] == "body_fy") fy.push_back(row.extra[k]);
        if (names[k] == "body_torque") torque.push_back(row.extra[k]);
      }
    }
  } watch;
  watch.names = sim.thermo_columns();
  BOOST_REQUIRE(run(sim, watch).exit == "completed");
  BOOST_REQUIRE(!watch.fy.empty());
  const auto mean = [](const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0) / double(v.size()); };
  const double V = 16.0, rho = 1.0 + g * (H - 8.0) / (c0 * c0), buoyancy = rho * g * V;
  BOOST_TEST_MESSAGE(fmt::format("load on the held body: fx {:.5f}, fy {:.5f} (rho g V = {:.5f}), torque {:.5f}", mean(watch.fx), mean(watch.fy), buoyancy,
                                 mean(watch.torque)));
  BOOST_TEST(std::abs(mean(watch.fy) / buoyancy - 1.0) < 0.015);
  BOOST_TEST(std::abs(mean(watch.fx)) < 0.01 * buoyancy);
  BOOST_TEST(std::abs(mean(watch.torque)) < 0.01 * buoyancy * 2.0);  // 1% of the force at the body's half-width
}
