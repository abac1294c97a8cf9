// Several materials in one SPAM term (spam/include/spam/sph/phases.hpp), as scenes: two liquids
// at rest in a tank (cases/two-layer-tank), where the pressure must be hydrostatic in both and the
// interface must hold; the two rocking as an internal standing wave under a lid
// (cases/internal-wave), whose period must be Lamb's; and a liquid on an elastic block, whose
// stress must be elastic and carry the weight. The pair terms themselves are checked against sums
// written out in test_spam.
#define BOOST_TEST_MODULE two_liquids
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <map>
#include <numbers>

#include <fmt/format.h>

#include "spam/app/case_loader.hpp"
#include "support.hpp"

using namespace spam;

namespace {

// cases/two-layer-tank: a heavy liquid (rest density 2) under a light one (rest density 1), each
// of depth H / 2, in a tank of mirrors, settled with friction for 15 sqrt(H / g) and then free for
// 20 sqrt(H / g) (sqrt(g H) = 1). The exact state is hydrostatic whatever the densities: row k's
// pressure is g (M_above + M_k / 2) / W, M the rows' masses counted in each frame, so the
// interface's jump of the gradient from rho_l g to rho_h g is in the reference too. The floor
// carries the whole weight, g M / W = 1.5 g H. The liquids must not mix.
struct Layers : Observer<2> {
  double from = 0.0, g = 0.0, W = 0.0;
  std::size_t heavy = 0;
  std::map<long, double> error;  // per row: the sum over frames of the row's mean pressure less its exact one
  std::map<long, long> frames;
  double floor = 0.0, speed = 0.0, heavy_top = -HUGE_VAL, light_bottom = HUGE_VAL, top_spread = 0.0;
  long floor_frames = 0;
  void frame(System<2>& s, const State<2>& y, std::uint64_t, double t) override {
    if (t < from) return;
    std::vector<double> p;
    for (auto& [name, values] : s.particle_arrays(t, y))
      if (name == "pressure") p = std::move(values);
    struct Row { double p = 0.0, mass = 0.0; long n = 0; };
    std::map<long, Row> rows;
    const auto& P = s.particles();
    double top_lo = HUGE_VAL;
    heavy_top = -HUGE_VAL, light_bottom = HUGE_VAL, speed = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double yi = y.x()(1, Eigen::Index(i));
      Row& r = rows[long(std::floor(yi))];
      r.p += p[i], r.mass += P.mass[i], ++r.n;
      speed = std::max(speed, y.v().col(Eigen::Index(i)).norm());
      if (P.group[i] == heavy) heavy_top = std::max(heavy_top, yi);
      else light_bottom = std::min(light_bottom, yi);
    }
    // The heavy liquid's top row: the particles within half a spacing of its highest.
    for (std::size_t i = 0; i < p.size(); ++i)
      if (P.group[i] == heavy && y.x()(1, Eigen::Index(i)) > heavy_top - 0.5) top_lo = std::min(top_lo, y.x()(1, Eigen::Index(i)));
    top_spread = std::max(top_spread, heavy_top - top_lo);
    double above = 0.0;
    for (auto it = rows.rbegin(); it != rows.rend(); ++it) {
      const Row& r = it->second;
      const double exact = g * (above + 0.5 * r.mass) / W, mean = r.p / double(r.n);
      error[it->first] += mean - exact, ++frames[it->first];
      above += r.mass;
    }
    floor += rows.at(0).p / double(rows.at(0).n) + 0.5 * g * rows.at(0).mass / W, ++floor_frames;
  }
};

// Settled for `settle` sqrt(H / g), then free for `rest` sqrt(H / g).
void check_two_layers(double W, double H, double g, double settle_times = 15, double rest_times = 20) {
  const double settle = settle_times * std::sqrt(H / g), rest = rest_times * std::sqrt(H / g);
  const std::vector<std::string> set = {
      fmt::format("terms.0.gravity.acceleration=[0.0, -{}]", g), fmt::format("stages.0.duration={}", settle),
      fmt::format("stages.1.duration={}", rest), "stages.1.frame_interval=5", fmt::format("diagnostics.0.start={}", settle),
      fmt::format("diagnostics.0.to={}", H + 1), fmt::format("diagnostics.1.points=[[{0}, {1}], [{0}, {2}]]", W, H / 4, 3 * H / 4),
      fmt::format("diagnostics.1.levels=[[{}]]", W / 2), fmt::format("particles.0.region.hi=[{}, {}]", W, H / 2),
      fmt::format("particles.1.region.lo=[0.0, {}]", H / 2), fmt::format("particles.1.region.hi=[{}, {}]", W, H),
      fmt::format("box.hi=[{}, {}]", W, 1.5 * H), fmt::format("terms.0.mirrors.2.offset=-{}", W), fmt::format("operations.2.position={}", W)};
  const auto doc = app::load_case(std::filesystem::path(SPAM_SOURCE_DIR) / "cases/two-layer-tank/case.toml", set);
  Simulation<2> sim = app::build_simulation<2>(doc.root());
  Layers watch;
  watch.from = settle + 1.0, watch.g = g, watch.W = W;
  watch.heavy = sim.system.particles().group_index("heavy");
  BOOST_REQUIRE(run(sim, watch).exit == "completed");
  const double weight = g * 1.5 * H;  // g M / W: the floor's pressure
  double worst = 0.0, alternation = 0.0;
  const long interior = long(H) - 5;  // rows more than the kernel range (4) below the surface
  for (long k = 0; k < interior; ++k) worst = std::max(worst, std::abs(watch.error.at(k) / double(watch.frames.at(k))));
  // Row to row on the errors: the exact profile's own kink at the interface (its gradient jumps
  // from rho_l g to rho_h g) is then taken out.
  std::vector<double> e;
  for (long k = 0; k < interior; ++k) e.push_back(watch.error.at(k) / double(watch.frames.at(k)));
  for (std::size_t k = 1; k + 1 < e.size(); ++k) alternation = std::max(alternation, std::abs(e[k] - 0.5 * (e[k - 1] + e[k + 1])));
  const double floor = watch.floor / double(watch.floor_frames);
  BOOST_TEST_MESSAGE(fmt::format("two layers {} x {}: floor {:.6f} (g M / W = {}), largest row error {:.2e} and alternation {:.2e} of g M / W, "
                                 "largest speed {:.2e} sqrt(g H); heavy top {:.4f} (its row's spread {:.2e}), light bottom {:.4f}",
                                 W, H, floor, weight, worst / weight, alternation / weight, watch.speed, watch.heavy_top, watch.top_spread,
                                 watch.light_bottom));
  // The single liquid's bounds (test_hydrostatic_tank): the floor within 1% of the weight, rows
  // within 0.5%, no alternation above 1%, speeds below 1e-3 sqrt(g H). A heavy liquid's density
  // 2% off (its weight is two thirds of the floor's) would move the floor by 1.3%, and the single
  // liquid's forms push the interface with twice g (test_spam:
  // two_liquids_at_one_pressure_stay_at_rest). Measured (40 x 20; the suite's 20 x 20): floor
  // 6e-4 (6e-4) below the weight, rows 0.37% (0.44%, the two beside the interface, where SPH
  // smooths the jump of the gradient), alternation 0.40% (0.37%), speeds 1.1e-4 (2.2e-4).
  BOOST_TEST(std::abs(floor - weight) < 0.01 * weight);
  BOOST_TEST(worst < 0.005 * weight);
  BOOST_TEST(alternation < 0.01 * weight);
  BOOST_TEST(watch.speed < 1e-3);
  // The interface stays put and flat: the heavy liquid's top row within a tenth of a spacing of
  // level, below every light particle by more than half a spacing (the lattice's row spacing is 1).
  BOOST_TEST(watch.top_spread < 0.1);
  BOOST_TEST(watch.light_bottom - watch.heavy_top > 0.5);
}

}  // namespace

// The suite's: the same tank half as wide, settled for 10 sqrt(H / g) and free for 5 (a third of
// the steps: its sanitized run is a minute).
BOOST_AUTO_TEST_CASE(two_small_layers_stay_hydrostatic) { check_two_layers(20, 20, 0.05, 10, 5); }

BOOST_AUTO_TEST_CASE(the_shipped_two_layers_stay_hydrostatic, *boost::unit_test::label("long")) { check_two_layers(40, 20, 0.05); }

// cases/internal-wave: the interface between a heavy liquid (rho_h = 2, depth h_h = 10) and a
// light one (rho_l = 1, h_l = 10) under a lid rocks in the tank's gravest mode, k = pi / W
// (W = 40). Lamb (Hydrodynamics, art. 231) gives for two layers between rigid horizontal walls
//   omega^2 = g k (rho_h - rho_l) / (rho_h coth(k h_h) + rho_l coth(k h_l)):
// the period 214.45 at g = 0.05. Measured from the zero crossings of the difference of the
// interface's levels at x = 6 and 34 (their common drift cancels), over the run's 2.3 periods.
// Measured 212.72 (-0.8%). The SPH interface stiffens the wave a little: the period came out
// 210.0 (-2.1%) with half the artificial viscosity and 211.1 (-1.6%) with half the amplitude;
// the compressibility (the wave's speed is 1/200 of c0) and the finite amplitude (eta / h about
// 0.03) are below 0.1%. Bound: 3%. A gravity 10% off moves the period by 5%, a heavy density of
// 2.2 for 2 by 7%.
BOOST_AUTO_TEST_CASE(an_internal_wave_has_lambs_period, *boost::unit_test::label("long")) {
  const auto doc = app::load_case(std::filesystem::path(SPAM_SOURCE_DIR) / "cases/internal-wave/case.toml", {});
  Simulation<2> sim = app::build_simulation<2>(doc.root());
  test::ThermoRows<2> rows;
  BOOST_REQUIRE(run(sim, rows).exit == "completed");
  const std::vector<double> left = rows["left_level"], right = rows["right_level"];
  std::vector<double> crossings;
  for (std::size_t r = 1; r < rows.rows.size(); ++r) {
    const double a = right[r - 1] - left[r - 1], b = right[r] - left[r];
    if (a * b < 0.0) crossings.push_back(rows.rows[r - 1].time + (rows.rows[r].time - rows.rows[r - 1].time) * a / (a - b));
  }
  BOOST_REQUIRE(crossings.size() >= 4u);
  const double measured = 2.0 * (crossings.back() - crossings.front()) / double(crossings.size() - 1);
  const double g = 0.05, k = std::numbers::pi / 40.0, coth = 1.0 / std::tanh(k * 10.0);
  const double lamb = 2.0 * std::numbers::pi / std::sqrt(g * k * (2.0 - 1.0) / (2.0 * coth + 1.0 * coth));
  BOOST_TEST_MESSAGE(fmt::format("internal wave: period {:.2f} over {} zero crossings, Lamb's {:.2f} ({:+.2f}%)", measured, crossings.size(), lamb,
                                 100.0 * (measured / lamb - 1.0)));
  BOOST_TEST(std::abs(measured / lamb - 1.0) < 0.03);
}

// A liquid (rest density 1, depth 10) on an elastic block (rest density 2, depth 10; Tait c0 = 10,
// shear modulus G = 50) in a tank W = 10 wide of free-slip mirrors, g = 0.05, settled with
// friction for 300 and left for 50. The block is laterally confined, so its strain is uniaxial:
// with the continuity density rho, the Jaumann rate gives S_yy = -G ln(rho / rho0) exactly
// (S_xx = -S_yy), and the vertical stress P_yy = p - S_yy carries the weight above it, g times
// the mass per width (the liquid's included), the floor the whole g M / W = 1.5.
BOOST_AUTO_TEST_CASE(a_liquid_on_an_elastic_block_is_carried_elastically, *boost::unit_test::label("long")) {
  Simulation<2> sim = test::case_from_text<2>("liquid-on-block", R"(
[[particles]]
group = "block"
spacing = 1.0
density = 2.0
region = { type = "box", lo = [0.0, 0.0], hi = [10.0, 10.0] }
[[particles]]
group = "liquid"
spacing = 1.0
density = 1.0
region = { type = "box", lo = [0.0, 10.0], hi = [10.0, 20.0] }
[box]
periodic = [false, false]
lo = [0.0, 0.0]
hi = [10.0, 30.0]
[[terms]]
type = "spam"
kernel = "wendland_c2"
h = 4.0
density = "continuity"
[terms.eos]
type = "tait"
c0 = 10.0
[[terms.materials]]
groups = "block"
eos = { type = "tait", rho0 = 2.0, c0 = 10.0 }
solid = { shear_modulus = 50.0 }
[terms.artificial_viscosity]
alpha = 0.1
beta = 0.0
[terms.density_diffusion]
delta = 0.1
[[terms.mirrors]]
normal = [0.0, 1.0]
condition = "free_slip"
[[terms.mirrors]]
normal = [1.0, 0.0]
condition = "free_slip"
[[terms.mirrors]]
normal = [-1.0, 0.0]
offset = -10.0
condition = "free_slip"
[terms.gravity]
acceleration = [0.0, -0.05]
[[terms]]
type = "friction"
tau = 10.0
stages = "settle"
[integrator]
type = "leapfrog"
dt = 0.05
[[stages]]
name = "settle"
duration = 300.0
thermo_interval = 10.0
[[stages]]
name = "rest"
duration = 50.0
thermo_interval = 10.0
)");
  struct Last : Observer<2> {
    std::vector<double> p;
    State<2> y{0, StateLayout{}};
    void frame(System<2>& s, const State<2>& state, std::uint64_t, double t) override {
      for (auto& [name, values] : s.particle_arrays(t, state))
        if (name == "pressure") p = values;
      y = state;
    }
  } last;
  BOOST_REQUIRE(run(sim, last).exit == "completed");
  const auto& P = sim.system.particles();
  const std::size_t block = P.group_index("block");
  const auto rho = last.y.field(last.y.field_index("density")), Syy = last.y.field(last.y.field_index("stress_yy"));
  struct Row { double Pyy = 0.0, S = 0.0, elastic = 0.0, mass = 0.0; long n = 0; bool solid = false; };
  std::map<long, Row> rows;
  for (std::size_t i = 0; i < last.p.size(); ++i) {
    Row& r = rows[long(std::floor(last.y.x()(1, Eigen::Index(i))))];
    r.Pyy += last.p[i] - Syy[i], r.mass += P.mass[i], ++r.n;
    if (P.group[i] == block) r.solid = true, r.S += Syy[i], r.elastic += -50.0 * std::log(rho[i] / 2.0);
  }
  const double g = 0.05, W = 10.0;
  double above = 0.0, worst_elastic = 0.0, worst_liquid = 0.0, worst_solid = 0.0, floor = 0.0;
  for (auto it = rows.rbegin(); it != rows.rend(); ++it) {
    const auto& [k, r] = *it;
    const double exact = g * (above + 0.5 * r.mass) / W, error = r.Pyy / double(r.n) - exact;
    above += r.mass;
    if (r.solid) {
      worst_elastic = std::max(worst_elastic, std::abs(r.S / r.elastic - 1.0));
      worst_solid = std::max(worst_solid, std::abs(error));
    } else if (k > 10 && k < 15) {  // the liquid more than a kernel range from the surface, off the interface row
      worst_liquid = std::max(worst_liquid, std::abs(error));
    }
    if (k == 0) floor = r.Pyy / double(r.n) + 0.5 * g * r.mass / W;
  }
  const double weight = g * above / W;  // g M / W = 0.05 (200 + 100) / 10
  BOOST_TEST_MESSAGE(fmt::format("liquid on a block: S_yy against -G ln(rho / rho0) within {:.1e}; floor {:.5f} (g M / W = {}); liquid rows within "
                                 "{:.2e}, block rows within {:.2e} of g M / W", worst_elastic, floor, weight, worst_liquid / weight, worst_solid / weight));
  // Measured: S_yy is -G ln(rho / rho0) to 7e-7 in every row of the block (the volume form of the
  // velocity gradient and of the continuity density agree; a mass-weighted gradient across the
  // interface put the block's top row at 31 times it); bound 5e-3, which a G or a Jaumann rate 1%
  // off fails. The floor carries the weight to 0.18% (bound 1%, as for the tanks: a block density 2%
  // off moves it by 1.3%); the liquid's rows off the surface and the interface to 0.18% (bound 0.5%).
  BOOST_TEST(worst_elastic < 5e-3);
  BOOST_TEST(std::abs(floor - weight) < 0.01 * weight);
  BOOST_TEST(worst_liquid < 0.005 * weight);
  // Not met: the block's rows alternate about their weight, by 6.6% of g M / W in the rows below the
  // interface, decaying with depth (0.2% at the floor). The pattern is static from the end of the
  // settling on: an odd-even (zero-energy) mode of SPH's stress divergence, which no term of the
  // solid damps (delta-SPH, which damps it in a liquid, would move the solid's density off its
  // strain). A regression bound: 10%.
  BOOST_TEST(worst_solid < 0.1 * weight);
}
