// cases/tank-obstacle: a liquid at rest in a tank of mirror walls over an obstacle of boundary
// particles (a polygon region, DualSPHysics's dynamic boundary particles held by `fixed`). At
// rest the pressure is hydrostatic wherever the liquid is, above the obstacle as beside it: a
// particle carries the weight of its column, p = g m (N_above + 1/2) per unit width with N_above
// the liquid particles above it in its lattice column (spacing 1, m = 1), which counts the
// liquid's own compression. Checked particle by particle over the frames of the free stage,
// away from the free surface's last kernel range.
#define BOOST_TEST_MODULE tank_obstacle
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <map>

#include <fmt/format.h>

#include "spam/app/case_loader.hpp"

using namespace spam;

namespace {

struct Watch : Observer<2> {
  double from = 0.0, depth = 0.0, g = 0.0;
  double worst = 0.0, worst_above = 0.0, speed = 0.0, obstacle_drift = 0.0;
  Columns<2> obstacle0;
  std::size_t checked = 0, checked_above = 0;
  std::array<double, 2> top{};  // the obstacle's flat top: x range, at y = top height
  double top_y = 0.0;
  void frame(System<2>& s, const State<2>& y, std::uint64_t, double t) override {
    const auto& p = s.particles();
    const std::uint8_t liquid = std::uint8_t(p.group_index("liquid")), obstacle = std::uint8_t(p.group_index("obstacle"));
    // The obstacle's particles stay put (to round-off: `fixed` zeroes their rates).
    if (obstacle0.cols() == 0) {
      for (std::size_t i = 0; i < p.size(); ++i)
        if (p.group[i] == obstacle) obstacle0.conservativeResize(2, obstacle0.cols() + 1), obstacle0.col(obstacle0.cols() - 1) = y.x().col(Eigen::Index(i));
    } else {
      Eigen::Index k = 0;
      for (std::size_t i = 0; i < p.size(); ++i)
        if (p.group[i] == obstacle) obstacle_drift = std::max(obstacle_drift, (y.x().col(Eigen::Index(i)) - obstacle0.col(k++)).norm());
    }
    if (t < from) return;
    std::vector<double> pressure;
    for (auto& [name, values] : s.particle_arrays(t, y))
      if (name == "pressure") pressure = std::move(values);
    std::map<long, std::vector<double>> columns;  // the liquid's heights by lattice column
    for (std::size_t i = 0; i < p.size(); ++i)
      if (p.group[i] == liquid) columns[long(std::floor(y.x()(0, Eigen::Index(i))))].push_back(y.x()(1, Eigen::Index(i)));
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (p.group[i] != liquid) continue;
      const Vec<2> x = y.x().col(Eigen::Index(i));
      speed = std::max(speed, y.v().col(Eigen::Index(i)).norm());
      if (x[1] > depth - 5.0) continue;  // the free surface's last kernel range (h = 4) and a row
      const auto& col = columns[long(std::floor(x[0]))];
      const double above = double(std::count_if(col.begin(), col.end(), [&](double h) { return h > x[1]; }));
      const double error = std::abs(pressure[i] - g * (above + 0.5)) / (g * depth);
      worst = std::max(worst, error);
      ++checked;
      if (x[0] > top[0] && x[0] < top[1] && x[1] > top_y) worst_above = std::max(worst_above, error), ++checked_above;
    }
  }
};

// The case at width W, depth H and g = 1 / H (sqrt(g H) = 1), the obstacle scaled with W:
// settling for 15 sqrt(H / g), free for 20 sqrt(H / g), frames every 5 time units.
void check_tank(double W, double H) {
  const double g = 1.0 / H, settle = 15 * std::sqrt(H / g), rest = 20 * std::sqrt(H / g), k = W / 40.0;
  const std::string polygon = fmt::format("[[{}, 0.0], [{}, 0.0], [{}, {}], [{}, {}]]", 14 * k, 26 * k, 23 * k, 8 * k, 17 * k, 8 * k);
  const auto doc = app::load_case(
      std::filesystem::path(SPAM_SOURCE_DIR) / "cases/tank-obstacle/case.toml",
      {"particles.0.region.vertices=" + polygon, "particles.1.region.regions.1.vertices=" + polygon,
       fmt::format("particles.1.region.regions.0.hi=[{}, {}]", W, H), fmt::format("box.hi=[{}, {}]", W, 1.5 * H),
       fmt::format("terms.0.mirrors.2.offset=-{}", W), fmt::format("terms.0.gravity.acceleration=[0.0, -{}]", g),
       fmt::format("operations.2.position={}", W), fmt::format("stages.0.duration={}", settle), fmt::format("stages.1.duration={}", rest),
       "stages.1.frame_interval=5", fmt::format("diagnostics.0.start={}", settle), fmt::format("diagnostics.0.to={}", H + 1)});
  Simulation<2> sim = app::build_simulation<2>(doc.root());
  Watch watch;
  watch.from = settle + 1.0, watch.depth = H, watch.g = g;
  watch.top = {17 * k, 23 * k}, watch.top_y = 8 * k;
  BOOST_REQUIRE(run(sim, watch).exit == "completed");
  BOOST_TEST_MESSAGE(fmt::format("tank {} x {} over an obstacle: largest pressure error {:.2e} of rho g H ({} samples), above the obstacle "
                                 "{:.2e} ({} samples); largest speed {:.2e} sqrt(g H); the obstacle moved {:.1e}",
                                 W, H, watch.worst, watch.checked, watch.worst_above, watch.checked_above, watch.speed, watch.obstacle_drift));
  BOOST_REQUIRE(watch.checked_above > 0);
  // Bounds of cases/hydrostatic-tank's test, particle by particle: within 0.75% of rho g H of
  // the column's weight (measured 0.59% on the 20 x 10 tank, 0.46% on the 40 x 20; a gravity 1%
  // off puts the floor 1% of rho g H off), speeds below 1e-3 sqrt(g H) (measured 4e-4 and
  // 2e-4). The obstacle does not move: `fixed` zeroes its rates exactly.
  BOOST_TEST(watch.worst < 0.0075);
  BOOST_TEST(watch.worst_above < 0.0075);
  BOOST_TEST(watch.speed < 1e-3);
  BOOST_TEST(watch.obstacle_drift == 0.0);
}

}  // namespace

BOOST_AUTO_TEST_CASE(a_small_tank_over_an_obstacle_stays_hydrostatic) { check_tank(20, 10); }

BOOST_AUTO_TEST_CASE(the_shipped_tank_over_an_obstacle_stays_hydrostatic, *boost::unit_test::label("long")) { check_tank(40, 20); }
