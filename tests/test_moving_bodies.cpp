// Bodies of particles whose motion is prescribed (the `moving` term) or held (`fixed`), and
// the load the rest of the model puts on them (the `load` diagnostic). The laws against their
// closed forms; the load on a body held in a liquid at rest against Archimedes' principle; a
// shaken tank of wall particles against the accelerated frame's hydrostatics.
#define BOOST_TEST_MODULE moving_bodies
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>

#include <Eigen/Dense>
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

// A SPAM term of a Tait liquid (rho0 = 1, gamma = 7) with a continuity density and artificial
// viscosity (alpha 0.1), Wendland's kernel of range h: the liquid of the tanks below.
std::string tait_liquid(double h, double c0) {
  return fmt::format(R"([[terms]]
type = "spam"
kernel = "wendland_c2"
h = {}
density = "continuity"
[terms.eos]
type = "tait"
rho0 = 1.0
c0 = {}
gamma = 7.0
[terms.artificial_viscosity]
alpha = 0.1
beta = 0.0
)",
                     h, c0);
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
{liquid}[terms.density_diffusion]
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
                                       fmt::arg("W", W), fmt::arg("H", H), fmt::arg("g", g), fmt::arg("liquid", tait_liquid(4.0, c0)),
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

// A closed tank of wall particles (Adami et al.'s boundary, three layers) full of liquid, shaken
// sideways by `moving`: x_tank = A (sin(w t - pi/2) + 1), a(t) = a0 cos(w t), a0 = A w^2 = 0.0987,
// slow beside sound (period T = 40: twenty crossings of the tank at c0 = 10). The liquid moves
// with the tank, and its pressure is the accelerated frame's hydrostatics, dp/dx = -rho a: the
// interior's slope is Newton's, and each wall particle's extrapolated pressure
// p_w = [sum p_f w + (g - a_w) . sum rho_f (x_w - x_f) w] / sum w (Adami et al.'s Eq. 27) lies on
// the liquid's profile only with its wall's acceleration a_w in it: without, it misses
// rho a (x_w - x_f), about rho |a| times 1.5 spacings. The liquid starts at rest on the t = 0
// profile, so that nothing rings; frames every T/8 to T/2 (a from +a0 through 0 to -a0); the
// profile a quadratic fit of the interior (the Tait pressure of a density linear in x bends by
// about 0.03 over the extrapolation, a third of rho a0 a spacing).
// Measured: the interior slope within 0.0013 of -rho a (1.3% of rho a0); the side walls' mean
// |p_w - profile| 5-12% of rho a0 (with a_w taken as 0, as before: 47-154% wherever |a| >= a0/2).
// Bounds: the slope within 2% of rho a0 (an acceleration or a pressure 5% off fails at the
// peaks); the walls within 25% of rho a0.
// Not met later: over the second half period a disturbance grows in the interior (its slope
// 8-11% off by t = 35-40, with a_w or without, at alpha 0.1 or 0.3, dt 0.05 or 0.02); the test
// stops at T/2.
BOOST_AUTO_TEST_CASE(a_shaken_tank_of_wall_particles_holds_the_accelerated_hydrostatics) {
  const double A = 4.0, T = 40.0, w = 2.0 * std::numbers::pi / T, c0 = 10.0, rho_c = 1.02, a0 = A * w * w;
  const double c2 = c0 * c0 * std::pow(rho_c, 6.0);  // dp/drho of the Tait liquid at rho_c
  const std::string text = fmt::format(R"(
[[particles]]
group = "walls"
spacing = 1.0
density = 1.0
origin = [0.5, 0.5]
region = {{ type = "difference", regions = [ {{ type = "box", lo = [-3.0, -3.0], hi = [23.0, 13.0] }},
                                           {{ type = "box", lo = [0.0, 0.0], hi = [20.0, 10.0] }} ] }}
[[particles]]
group = "liquid"
spacing = 1.0
density = 1.0
origin = [0.5, 0.5]
region = {{ type = "box", lo = [0.0, 0.0], hi = [20.0, 10.0] }}
[box]
lo = [-10.0, -10.0]
hi = [40.0, 20.0]
{liquid}[terms.boundary_particles]
groups = "walls"
[[terms]]
type = "moving"
groups = "walls"
motion = "oscillation"
amplitude = [{A}, 0.0]
period = {T}
phase = {phase}
[[initial]]
type = "field"
name = "density"                 # (the walls' is their fluid's, made anew at each evaluation)
value = {rho_left}
gradient = [{slope}, 0.0]
[neighbour]
skin = 0.5
[integrator]
type = "leapfrog"
dt = 0.05
[[stages]]
name = "shake"
duration = {half}
thermo_interval = {half}
frame_interval = {eighth}
)",
                                       fmt::arg("liquid", tait_liquid(3.0, c0)), fmt::arg("A", A), fmt::arg("T", T), fmt::arg("phase", -0.5 * std::numbers::pi),
                                       fmt::arg("rho_left", rho_c + rho_c * a0 / c2 * 10.0), fmt::arg("slope", -rho_c * a0 / c2), fmt::arg("half", 0.5 * T), fmt::arg("eighth", 0.125 * T));
  Simulation<2> sim = build<2>(text);
  struct Watch : Observer<2> {
    double A, w;
    std::vector<double> times, slopes, walls;  // the interior's dp/dx; the side walls' mean |p_w - line|
    void frame(System<2>& s, const State<2>& y, std::uint64_t, double t) override {
      const double shift = A * (std::sin(w * t - 0.5 * std::numbers::pi) + 1.0);
      std::vector<double> p;
      for (auto& [name, values] : s.particle_arrays(t, y))
        if (name == "pressure") p = values;
      const auto& group = s.particles().group;
      const std::uint32_t liquid = std::uint32_t(std::find(s.particles().group_names.begin(), s.particles().group_names.end(), "liquid") -
                                                 s.particles().group_names.begin());
      // The interior (a kernel range from every wall): p = p0 + p1 x + p2 x^2 by least squares
      // (the Tait pressure of a density linear in x bends by about 0.03 over the extrapolation
      // to the walls, a third of rho |a| a spacing).
      Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
      Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
      for (std::size_t i = 0; i < p.size(); ++i) {
        const double x = y.x()(0, Eigen::Index(i)) - shift, z = y.x()(1, Eigen::Index(i));
        if (group[i] != liquid || x < 3.0 || x > 17.0 || z < 3.0 || z > 7.0) continue;
        const Eigen::Vector3d b(1.0, x - 10.0, (x - 10.0) * (x - 10.0));
        normal += b * b.transpose(), rhs += b * p[i];
      }
      const Eigen::Vector3d q = normal.ldlt().solve(rhs);
      const double slope = q[1];  // at the middle, x = 10
      double off = 0.0, m = 0.0;
      for (std::size_t i = 0; i < p.size(); ++i) {
        const double x = y.x()(0, Eigen::Index(i)) - shift, z = y.x()(1, Eigen::Index(i));
        // The side walls' two inner layers (the third, a kernel range h from the liquid, has no
        // fluid neighbour and no pressure), away from the corners.
        if (group[i] == liquid || (x > 0.0 && x < 20.0) || x < -2.0 || x > 22.0 || z < 3.0 || z > 7.0) continue;
        off += std::abs(p[i] - (q[0] + q[1] * (x - 10.0) + q[2] * (x - 10.0) * (x - 10.0))), m += 1;
      }
      times.push_back(t), slopes.push_back(slope), walls.push_back(off / m);
    }
  } watch;
  watch.A = A, watch.w = w;
  BOOST_REQUIRE(run(sim, watch).exit == "completed");
  BOOST_REQUIRE(watch.times.size() == 5);
  for (std::size_t k = 0; k < 5; ++k) {
    const double a = a0 * std::cos(w * watch.times[k]), newton = -rho_c * a;
    BOOST_TEST_MESSAGE(fmt::format("t = {}: a = {:.5f}, interior dp/dx {:.6f} against -rho a = {:.6f} (off by {:.1f}% of rho a0); side walls |p_w - profile| {:.5f} = {:.1f}% of rho a0",
                                   watch.times[k], a, watch.slopes[k], newton, 100.0 * (watch.slopes[k] - newton) / (rho_c * a0), watch.walls[k],
                                   100.0 * watch.walls[k] / (rho_c * a0)));
    BOOST_TEST(std::abs(watch.slopes[k] - newton) < 0.02 * rho_c * a0);
    BOOST_TEST(watch.walls[k] < 0.25 * rho_c * a0);
  }
}

// A rotation across a periodic face: a 4 x 2 block turned a quarter turn about a centre beside
// the face, so that half its particles cross it and are wrapped to the far side (at the
// neighbour rebuilds of a pair term beside it). Each turns about the image of the centre it is
// near (the nearest image of x - c): rigid to the integrator's order, as in the open box above
// (here omega dt = 0.002, for the pair term's stiff vibration, which the law overrides).
// Taking x - c as it stands, a wrapped particle would turn about a centre a period away and leave
// the block at once.
BOOST_AUTO_TEST_CASE(a_rotating_body_turns_rigidly_across_a_periodic_face) {
  Simulation<2> sim = build<2>(R"(
[[particles]]
group = "body"
spacing = 1.0
region = { type = "box", lo = [0.0, 0.0], hi = [4.0, 2.0] }
[box]
periodic = [true, true]
lo = [0.25, -5.0]
hi = [10.25, 5.0]
[[terms]]
type = "pair"
potential = "hoover"
[[terms]]
type = "moving"
groups = "body"
motion = "rotation"
centre = [0.3, 1.0]
omega = 0.1
[neighbour]
skin = 0.1
[integrator]
type = "leapfrog"
dt = 0.02
[[stages]]
name = "run"
duration = 15.7
thermo_interval = 15.7
)");
  const Columns<2> x0 = sim.state.x();
  Observer<2> quiet;
  const RunResult result = run(sim, quiet);
  BOOST_REQUIRE_MESSAGE(result.exit == "completed", result.exit << ": " << (result.stop ? result.stop->reason : ""));
  const double turn = 0.1 * 15.7;
  const Vec<2> c(0.3, 1.0);
  int crossed = 0;
  for (Eigen::Index i = 0; i < x0.cols(); ++i) {
    const Vec<2> x = sim.state.x().col(now(sim, i));
    crossed += x.x() > 5.25;  // wrapped to the far side
    const Vec<2> r0 = x0.col(i) - c, r = sim.system.box().minimum_image(x - c);
    const Vec<2> exact(std::cos(turn) * r0.x() - std::sin(turn) * r0.y(), std::sin(turn) * r0.x() + std::cos(turn) * r0.y());
    BOOST_TEST((r - exact).norm() < 1e-4 * r0.norm());
  }
  BOOST_TEST(crossed > 0);
}
