// cases/phi4-heat-flow (Sec. IV, Fig. 5) at reduced size (N = 50): the thermostats hold the end
// temperatures, heat flows down the gradient, and the heat current measured on the bonds equals
// the power the hot thermostat delivers.
#define BOOST_TEST_MODULE phi4_heat_flow
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <numeric>

#include <fmt/format.h>

#include "spam/app/case_loader.hpp"
#include "spam/core/diagnostic.hpp"
#include "spam/md/chain_profile.hpp"
#include "spam/md/heat_current.hpp"

using namespace spam;

namespace {

constexpr double kTransient = 2000.0, kAverage = 20000.0;

// The case at N = 50, sampled every step, with a transient stage and an averaging stage.
Simulation<1> reduced(const std::string& file) {
  const auto path = app::case_file(std::string(SPAM_SOURCE_DIR) + "/cases/phi4-heat-flow/" + file);
  CaseDocument doc = app::load_case(path, {"particles.count=50", fmt::format("diagnostics.0.start={}", kTransient), "diagnostics.0.every=1",
                                           fmt::format("stages.0.duration={}", kTransient), "stages.0.name=\"transient\"",
                                           "stages.0.thermo_interval=1000", "stages.0.frame_interval=2000"});
  // A second stage for the average: same settings, longer.
  Simulation<1> sim = app::build_simulation<1>(doc.root());
  Stage average = sim.stages[0];
  average.name = "average";
  average.steps = std::uint64_t(std::lround(kAverage / average.dt));
  average.frame_every = average.steps;
  sim.stages.push_back(average);
  return sim;
}

struct Ends : Observer<1> {
  void frame(System<1>&, const State<1>& y, std::uint64_t, double t) override {
    times.push_back(t);
    globals.emplace_back(y.globals().begin(), y.globals().end());
  }
  std::vector<double> times;
  std::vector<std::vector<double>> globals;
};

const md::ChainProfile<1>& profile_of(const Simulation<1>& s) {
  return dynamic_cast<const md::ChainProfile<1>&>(*s.diagnostics.at(0));
}

// The power a configurational thermostat (Eq. 17: x' = v + zeta F) puts into the chain: with
// E = K + Phi, dE/dt = sum v.F + grad Phi.(v + zeta F) = -zeta F^2 over its particles, F = -grad
// Phi. Averaged over the steps after `from`.
class ConfigurationalPower final : public Diagnostic<1> {
 public:
  ConfigurationalPower(std::string group, std::string zeta, double from) : group_(std::move(group)), zeta_(std::move(zeta)), from_(from) {}
  std::string_view name() const override { return "configurational_power"; }
  void after_step(System<1>& s, const State<1>& y, double t, double) override {
    if (t <= from_) return;
    s.configurational(t, y, forces_, laplacian_);
    const double zeta = y.globals()[y.global_index(zeta_)];
    const auto& names = s.particles().group_names;
    for (std::size_t i = 0; i < y.particles(); ++i)
      if (names[std::size_t(s.particles().group[i])] == group_) sum_ -= zeta * forces_(0, Eigen::Index(i)) * forces_(0, Eigen::Index(i));
    ++samples_;
  }
  double power() const { return sum_ / double(samples_); }

 private:
  std::string group_, zeta_;
  double from_, sum_ = 0.0;
  long samples_ = 0;
  Columns<1> forces_;
  std::vector<double> laplacian_;
};

double mean(const std::vector<double>& v, std::size_t from, std::size_t to) {
  return std::accumulate(v.begin() + std::ptrdiff_t(from), v.begin() + std::ptrdiff_t(to), 0.0) / double(to - from);
}

}  // namespace

// Nose-Hoover (Eq. 16): <zeta'> = 0 in a steady state makes <v_1^2> = T_cold exactly, up to
// (zeta(t2) - zeta(t1)) / (t2 - t1) ~ 1e-4 over 20000 time units, plus the difference between
// sampling every step and the time integral: measured within 2e-4 relative; tolerance 0.5%.
BOOST_AUTO_TEST_CASE(nose_hoover_ends_hold_their_temperatures_and_heat_flows, *boost::unit_test::label("long")) {
  Simulation<1> s = reduced("case.toml");
  Ends ends;
  BOOST_REQUIRE(run(s, ends).exit == "completed");
  const auto& p = profile_of(s);
  const std::vector<double> t = p.kinetic_profile();
  BOOST_TEST_MESSAGE("T_kinetic: first " << t.front() << ", last " << t.back() << ", heat flux " << p.heat_flux()
                                         << ", gradient " << p.temperature_gradient());
  BOOST_TEST(t.front() == 0.1, boost::test_tools::tolerance(0.005));
  BOOST_TEST(t.back() == 0.2, boost::test_tools::tolerance(0.005));
  // Heat flows from hot (high ids) to cold: the current is negative, the gradient positive.
  BOOST_TEST(mean(t, 12, 25) < mean(t, 25, 38));
  BOOST_TEST(p.temperature_gradient() > 0.0);
  BOOST_TEST(p.heat_flux() < 0.0);

  // Energy bookkeeping: the hot reservoir's energy kT s + zeta^2 / 2 (n = tau = 1) falls by the
  // heat it puts into the chain; in a steady state that is the current through every bond.
  // Globals: zeta_cold, zeta_cold_s, zeta_hot, zeta_hot_s. Frames: t = 0, 2000, 22000.
  BOOST_REQUIRE(ends.times.size() == 3u);
  const auto reservoir = [&](std::size_t f) { return 0.2 * ends.globals[f][3] + 0.5 * ends.globals[f][2] * ends.globals[f][2]; };
  const double delivered = -(reservoir(2) - reservoir(1)) / kAverage;
  BOOST_TEST_MESSAGE("hot thermostat delivers " << delivered << ", bonds carry " << -p.heat_flux());
  // The chain's stored energy can change by O(N kT) ~ 8 over the window, against Q t ~ 900:
  // tolerance 2% (measured 3e-4).
  BOOST_TEST(-p.heat_flux() == delivered, boost::test_tools::tolerance(0.02));
}

// The configurational thermostat (Eq. 17) controls <F^2> / <grad^2 Phi> at the ends, exactly in
// the long-time limit, by the same <zeta'> = 0 argument. Tolerance 0.5%.
BOOST_AUTO_TEST_CASE(configurational_ends_hold_their_configurational_temperatures, *boost::unit_test::label("long")) {
  Simulation<1> s = reduced("configurational.toml");
  auto hot_end = std::make_unique<ConfigurationalPower>("last", "zeta_hot", kTransient);
  auto cold_end = std::make_unique<ConfigurationalPower>("first", "zeta_cold", kTransient);
  const ConfigurationalPower &hot_power = *hot_end, &cold_power = *cold_end;
  s.diagnostics.push_back(std::move(hot_end));
  s.diagnostics.push_back(std::move(cold_end));
  Observer<1> none;
  BOOST_REQUIRE(run(s, none).exit == "completed");
  const auto& p = profile_of(s);
  const double hot = hot_power.power(), cold = cold_power.power();
  const std::vector<double> tc = p.configurational_profile(), tk = p.kinetic_profile();
  BOOST_TEST_MESSAGE("T_configurational: first " << tc.front() << ", last " << tc.back() << "; T_kinetic: " << tk.front() << ", "
                                                 << tk.back() << "; heat flux " << p.heat_flux());
  BOOST_TEST(tc.front() == 0.1, boost::test_tools::tolerance(0.005));
  BOOST_TEST(tc.back() == 0.2, boost::test_tools::tolerance(0.005));
  BOOST_TEST(p.temperature_gradient() > 0.0);
  BOOST_TEST(p.heat_flux() < 0.0);
  // Energy bookkeeping, as for Nose-Hoover above: in a steady state the hot thermostat's power,
  // the current through the bonds and the power the cold one takes out are one number; the
  // chain's stored energy can change by O(N kT) ~ 8 over the window against Q t ~ 450: tolerance
  // 2% on the bonds and on the two ends' balance (measured 1.1% and 0.3%).
  BOOST_TEST_MESSAGE("hot thermostat delivers " << hot << ", bonds carry " << -p.heat_flux() << ", cold takes " << -cold);
  BOOST_TEST(hot > 0.0);
  BOOST_TEST(-p.heat_flux() == hot, boost::test_tools::tolerance(0.02));
  BOOST_TEST(-cold == hot, boost::test_tools::tolerance(0.02));
}

// The Green-Kubo side (md/heat_current.hpp, cases/phi4-heat-flow/green-kubo.toml) at reduced size:
// a ring of 64 at kT = 0.15, 100 time units with the Langevin bath, then 500 free, a sample every
// step. Its correlation table equals the direct average over every origin, computed here from
// the thermo column heat_current and the kinetic energy at the same steps: C(k) = sum_n J_n
// J_{n-k} / (samples - k), kappa(tau) = a / (N T^2) times the trapezoids of C, T = 2 K / N at
// each sample, averaged. Equal to round-off (1e-10 of the largest |C| and kappa: sums of 5e3
// products in another order); a lag off by one sample or a missing trapezoid half fails it by
// percent.
BOOST_AUTO_TEST_CASE(the_green_kubo_table_is_the_direct_average_over_origins) {
  const auto path = app::case_file(std::string(SPAM_SOURCE_DIR) + "/cases/phi4-heat-flow/green-kubo.toml");
  CaseDocument doc = app::load_case(path, {"particles.count=64", "box.hi=[64.5]", "stages.0.duration=100", "stages.0.thermo_interval=0.05",
                                           "stages.0.frame_interval=100", "stages.1.duration=500", "stages.1.thermo_interval=0.05",
                                           "stages.1.frame_interval=500", "diagnostics.0.start=100", "diagnostics.0.window=20",
                                           "diagnostics.0.every=1"});
  Simulation<1> sim = app::build_simulation<1>(doc.root());
  struct Rows : Observer<1> {
    void thermo(const ThermoRow& r) override {
      if (r.time >= 100.0 - 1e-9) J.push_back(r.extra.at(0)), T.push_back(2.0 * r.kinetic / 64.0);
    }
    std::vector<double> J, T;
  } rows;
  BOOST_REQUIRE(run(sim, rows).exit == "completed");
  const auto& gk = dynamic_cast<const md::HeatCurrent<1>&>(*sim.diagnostics.at(0));
  const auto table = gk.correlation();
  const std::size_t n = rows.J.size(), lags = 401;  // a window of 20 at dt = 0.05
  BOOST_REQUIRE(table.size() == lags);
  BOOST_TEST(gk.results().at(0).second == double(n));
  const double T = std::accumulate(rows.T.begin(), rows.T.end(), 0.0) / double(n);
  BOOST_TEST(std::abs(gk.temperature() / T - 1.0) < 1e-12);
  std::vector<double> C(lags, 0.0);
  for (std::size_t k = 0; k < lags; ++k) {
    for (std::size_t i = k; i < n; ++i) C[k] += rows.J[i] * rows.J[i - k];
    C[k] /= double(n - k);
  }
  double integral = 0.0, largest_c = 0.0, largest_kappa = 0.0, worst_c = 0.0, worst_kappa = 0.0;
  for (std::size_t k = 0; k < lags; ++k) {
    if (k) integral += 0.5 * (C[k] + C[k - 1]) * 0.05;
    const double kappa = integral / (64.0 * T * T);
    BOOST_TEST(std::abs(table[k][0] - 0.05 * double(k)) < 1e-12);
    worst_c = std::max(worst_c, std::abs(table[k][1] - C[k]));
    worst_kappa = std::max(worst_kappa, std::abs(table[k][2] - kappa));
    largest_c = std::max(largest_c, std::abs(C[k]));
    largest_kappa = std::max(largest_kappa, std::abs(kappa));
  }
  BOOST_TEST_MESSAGE("samples " << n << ", T " << T << ", C(0) " << C[0] << ", kappa(20) " << table.back()[2] << "; differences " << worst_c << ", "
                                << worst_kappa);
  BOOST_TEST(worst_c < 1e-10 * largest_c);
  BOOST_TEST(worst_kappa < 1e-10 * largest_kappa);
}

// The two estimates of the phi^4 chain's conductivity (the README's table): Green-Kubo on the free
// ring of 256 at kT near 0.15 (green-kubo.toml, seeds 1 and 2: 40.9 and 32.0, the free runs at
// kT = 0.147 and 0.144) against chain_profile's -Q / (dT/dx) between reservoirs at 0.1 and 0.2
// (case.toml at N = 200, 100000 time units: 37.3). Four seeds put the Green-Kubo value at
// 38.4 +- 2.2 (one seed's spread 4.4, so two seeds' mean +- 3.1, 8%); the nonequilibrium chain's
// statistical error is about 5% (N = 200 and 400 differ by 7%); kappa's fall with temperature
// puts the ring's about 4% above the chain's mean 0.15. Together about 10%: the two must agree
// within 25% (2.5 of it). A bond current with a factor of 2 off would move the nonequilibrium
// value by 2 and the Green-Kubo one by 4; a T in place of T^2 by 6.7; both fail.
BOOST_AUTO_TEST_CASE(the_green_kubo_conductivity_meets_the_nonequilibrium_one, *boost::unit_test::label("long")) {
  const std::string dir = std::string(SPAM_SOURCE_DIR) + "/cases/phi4-heat-flow/";
  const auto result = [](const Simulation<1>& sim, const std::string& key) {
    for (const auto& d : sim.diagnostics)
      for (const auto& [k, v] : d->results())
        if (k == key) return v;
    BOOST_FAIL("no result " << key);
    return 0.0;
  };
  double green_kubo = 0.0;
  for (const int seed : {1, 2}) {
    Simulation<1> ring = app::build_simulation<1>(app::load_case(app::case_file(dir + "green-kubo.toml"),
                                                                 {fmt::format("initial.0.seed={}", seed), fmt::format("operations.0.seed={}", seed + 10)})
                                                      .root());
    Observer<1> quiet;
    BOOST_REQUIRE(run(ring, quiet).exit == "completed");
    BOOST_TEST_MESSAGE("seed " << seed << ": kT " << result(ring, "temperature_gk") << ", kappa " << result(ring, "conductivity_gk"));
    green_kubo += 0.5 * result(ring, "conductivity_gk");
  }
  Simulation<1> chain = app::build_simulation<1>(app::load_case(app::case_file(dir + "case.toml"), {"particles.count=200"}).root());
  Observer<1> quiet;
  BOOST_REQUIRE(run(chain, quiet).exit == "completed");
  const double nonequilibrium = result(chain, "conductivity");
  BOOST_TEST_MESSAGE("Green-Kubo " << green_kubo << ", nonequilibrium (N = 200) " << nonequilibrium);
  BOOST_TEST(green_kubo / nonequilibrium == 1.0, boost::test_tools::tolerance(0.25));
}
