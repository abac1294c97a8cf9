// cases/column-spam-equilibrium (Sec. X, Fig. 12), the 500-particle column (small.toml): the
// equilibrated SPAM density profile against the exact hydrostatic solution for the same
// equation of state, P = rho^3 - rho^2, solved here: dP/dy = -rho g, i.e.
// drho/dy = -rho g / P'(rho) = -g / (3 rho - 2), from the free surface (P = 0, rho = 1) down,
// with the height H fixed by the mass per unit width, int_0^H rho dy = N m / W.
#define BOOST_TEST_MODULE column_spam
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <filesystem>
#include <map>
#include <numbers>
#include <tuple>
#include <vector>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include "spam/app/case_loader.hpp"
#include "spam/app/run_case.hpp"
#include "spam/sph/lucy.hpp"
#include "support.hpp"

using namespace spam;
namespace fs = std::filesystem;

namespace {

// rho(s) at depth s below the surface by RK4 on drho/ds = g / (3 rho - 2), rho(0) = 1, and the
// mass per width above depth s; `step` 1e-3.
struct Hydrostatic {
  double g;
  std::vector<double> rho, mass;  // at s = k * step
  double step = 1e-3;
  explicit Hydrostatic(double g_, double depth) : g(g_) {
    double r = 1.0, m = 0.0;
    const auto f = [&](double x) { return g / (3.0 * x - 2.0); };
    for (double s = 0.0; s <= depth; s += step) {
      rho.push_back(r);
      mass.push_back(m);
      const double k1 = f(r), k2 = f(r + 0.5 * step * k1), k3 = f(r + 0.5 * step * k2), k4 = f(r + step * k3);
      const double next = r + step / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
      m += 0.5 * step * (r + next);
      r = next;
    }
  }
  // The height whose column holds `m` per unit width.
  double height(double m) const {
    std::size_t k = 0;
    while (k + 1 < mass.size() && mass[k] < m) ++k;
    return double(k) * step;
  }
  double at_depth(double s) const { return rho.at(std::size_t(std::lround(s / step))); }
};

}  // namespace

BOOST_AUTO_TEST_CASE(equilibrium_profile_is_hydrostatic, *boost::unit_test::label("long")) {
  // Shortened from 400 to 300 time units, averaged over the last 60 (the friction time is 10).
  const auto [out, exit] = test::run_case("spam-test-column-spam", "cases/column-spam-equilibrium/small.toml",
                                          {"stages.0.duration=300", "diagnostics.0.start=240"});
  BOOST_REQUIRE(exit == "completed");
  const double g = 0.064, width = 8.0, particles = 500.0, h = 3.0;
  const Hydrostatic exact(g, 100.0);
  const double H = exact.height(particles / width);
  BOOST_TEST_MESSAGE("hydrostatic height " << H << ", mean density " << particles / width / H);
  // The case's g gives the paper's mean density 8/5 (and aspect ratio H / W ~ 5).
  BOOST_TEST(particles / width / H == 1.6, boost::test_tools::tolerance(0.01));

  struct Bin {
    double y, rho, samples;
  };
  std::vector<Bin> bins;
  {
    std::istringstream csv(test::read_file(out / "profile.csv"));
    std::string line;
    std::getline(csv, line);
    BOOST_REQUIRE(line == "y,density,samples");
    while (std::getline(csv, line)) {
      Bin b{};
      BOOST_REQUIRE(std::sscanf(line.c_str(), "%lf,%lf,%lf", &b.y, &b.rho, &b.samples) == 3);
      bins.push_back(b);
    }
  }
  // Hydrostatic balance in the mass coordinate: the pressure at a height carries the weight
  // above it, P(rho(y)) = g M(y), M the mass per unit width above y. M is counted from the
  // particles (the profile's samples: each of the 500 particles once per sample), with no
  // kernel in it; rho is the SPAM density. Against the exact profile in y (the message below)
  // this removes the column's shift: the floor's layer, short of neighbours below, is
  // compressed and lowers everything above it by about half a layer, which shows as a profile
  // 1% low in y. The interior as before: a kernel range h above the floor and 2h below the
  // free surface (whose density deficit reaches a kernel range in).
  double total = 0.0;
  for (const Bin& b : bins) total += b.samples;
  const double samples = total / particles;  // sampling times
  const auto balance = [&](double g_assumed) {
    double above = 0.0, worst = 0.0, mean = 0.0;
    int n = 0;
    for (auto b = bins.rbegin(); b != bins.rend(); ++b) {
      const double M = (above + 0.5 * b->samples) / samples / width;  // mass per width above the bin's middle
      above += b->samples;
      if (b->y < h || b->y > H - 2 * h) continue;
      double rho = 1.5;  // P(rho) = rho^3 - rho^2 = g M by Newton, on the branch rho > 1
      for (int k = 0; k < 50; ++k) rho -= (rho * rho * rho - rho * rho - g_assumed * M) / (3 * rho * rho - 2 * rho);
      const double e = b->rho / rho - 1.0;
      worst = std::max(worst, std::abs(e));
      mean += e;
      ++n;
    }
    return std::make_tuple(mean / n, worst, n);
  };
  const auto [mean, worst, interior] = balance(g);
  BOOST_TEST_MESSAGE("P(rho) against g M in " << interior << " interior bins: mean " << mean << ", largest " << worst);
  // Measured: mean +0.04%, largest 0.19%. The bounds: 0.3% on the mean and 1% in any bin
  // (a bin's mid-point mass is uncertain by where its layers lie within it, up to half a
  // layer, 0.6 per width, most where M is small). A g or a pressure off by 10% moves the mean
  // by 2% (the same data against 0.9 g and 1.1 g, checked next), seven times the bound.
  BOOST_TEST(interior > 25);
  BOOST_TEST(std::abs(mean) < 0.003);
  BOOST_TEST(worst < 0.01);
  for (const double wrong : {0.9 * g, 1.1 * g}) BOOST_TEST(std::abs(std::get<0>(balance(wrong))) > 0.015);

  double top = 0.0, in_y = 0.0;
  int n_y = 0;
  for (const Bin& b : bins) {
    top = std::max(top, b.y);
    if (b.y < h || b.y > H - 2 * h) continue;
    in_y += b.rho / exact.at_depth(H - b.y) - 1.0;
    ++n_y;
  }
  BOOST_TEST_MESSAGE("against the exact profile in y: mean " << in_y / n_y << " (the floor layer's shift); top bin at " << top);
  BOOST_TEST(std::abs(top - H) < h);  // the free surface where the exact column ends
}

namespace {
struct Rows : Observer<2> {
  std::vector<std::string> names;
  std::vector<ThermoRow> rows;
  void columns(const std::vector<std::string>& c) override { names = c; }
  void thermo(const ThermoRow& r) override { rows.push_back(r); }
  std::size_t column(const std::string& n) const { return std::size_t(std::find(names.begin(), names.end(), n) - names.begin()); }
};

// The thermo rows of a shortened run (each case file is run once for both tests).
const Rows& collapse(const std::string& file) {
  static std::map<std::string, Rows> done;
  if (const auto it = done.find(file); it != done.end()) return it->second;
  // Equilibrate 60 (six friction times), collapse 20; close pairs nearer than a quarter spacing.
  const std::vector<std::string> o{"stages.0.duration=60", "stages.1.duration=20", "diagnostics.2.distance=0.25"};
  Simulation<2> sim = app::build_simulation<2>(app::load_case(fs::path(SPAM_SOURCE_DIR) / "cases/column-spam-collapse" / file, o).root());
  Rows r;
  BOOST_REQUIRE(run(sim, r).exit == "completed");
  return done[file] = std::move(r);
}
}  // namespace

// cases/column-spam-collapse (Sec. X, Fig. 13) at its 640 particles: released, the column
// spreads and rarefaction from its free sides puts much of it in tension, where at rest only the
// surface layer is; momentum along x stays zero (every pair force is antisymmetric, the floor
// and gravity act along y). Without the core potential the particles clump into strings.
BOOST_AUTO_TEST_CASE(collapse_puts_the_column_in_tension, *boost::unit_test::label("long")) {
  const Rows& r = collapse("case.toml");
  const std::size_t tension = r.column("tensile_fraction"), front = r.column("front_position"), px = r.column("momentum_x");
  double at_rest = 0.0, peak = 0.0, largest_px = 0.0;
  for (const auto& row : r.rows) {
    if (row.time <= 60.0) at_rest = row.extra.at(tension);
    else peak = std::max(peak, row.extra.at(tension));
    largest_px = std::max(largest_px, std::abs(row.extra.at(px)));
  }
  const double spread = r.rows.back().extra.at(front) - r.rows.at(60).extra.at(front);
  BOOST_TEST_MESSAGE("tensile fraction at rest " << at_rest << ", peak in the collapse " << peak << "; front moved " << spread
                                                 << "; largest |p_x| " << largest_px);
  // Measured 0.06 (the surface layer) and 0.82.
  BOOST_TEST(at_rest < 0.15);
  BOOST_TEST(peak > 0.4);
  BOOST_TEST(spread > 3.0);  // the front moves out (about 7 in 20 time units)
  BOOST_TEST(largest_px < 1e-10);
}

BOOST_AUTO_TEST_CASE(without_the_core_particles_form_strings, *boost::unit_test::label("long")) {
  const auto close = [](const Rows& r) { return r.rows.back().extra.at(r.column("close_fraction")); };
  const double with = close(collapse("case.toml")), without = close(collapse("no-core.toml"));
  BOOST_TEST_MESSAGE("particles with a neighbour nearer than a quarter spacing: " << with << " with the core, " << without << " without");
  // Measured 0.05 with the core and 0.18 without, 20 time units after the release.
  BOOST_TEST(without > 2.0 * with + 0.02);
}

namespace {
// cases/column-spam-collapse/tension.toml for 60 time units with the overrides.
Rows stretched(std::vector<std::string> o) {
  o.push_back("stages.0.duration=60");
  Simulation<2> sim = app::build_simulation<2>(app::load_case(fs::path(SPAM_SOURCE_DIR) / "cases/column-spam-collapse/tension.toml", o).root());
  Rows r;
  BOOST_REQUIRE(run(sim, r).exit == "completed");
  return r;
}
}  // namespace

// The tensile instability of the collapse's fluid (tension.toml): a lattice of it in uniform
// tension (density 0.9, P = -0.081), nudged with noise of kT = 1e-8, breaks up into clumps;
// compressed to density 1.1 (P = +0.133) it is stable, and so it is in tension with Monaghan's
// artificial stress (epsilon = 0.5).
BOOST_AUTO_TEST_CASE(tension_makes_the_particles_clump_unless_artificial_stress_holds_them, *boost::unit_test::label("long")) {
  const double a = 1.0540925533894598, compressed = 0.9534625892455922;
  const Rows tension = stretched({});
  const Rows pressure = stretched({fmt::format("particles.spacing={}", compressed), "box.lo=[0.0, -0.4128614119223852]",
                                   "box.hi=[19.069251784911845, 16.101595064973022]"});
  const Rows remedied = stretched({"terms.0.artificial_stress.epsilon=0.5", fmt::format("terms.0.artificial_stress.spacing={}", a)});
  const auto report = [](const Rows& r, const char* what) {
    const double k0 = r.rows.front().kinetic, k = r.rows.back().kinetic, close = r.rows.back().extra.at(r.column("close_fraction"));
    BOOST_TEST_MESSAGE(what << ": kinetic energy " << k0 << " -> " << k << ", close fraction " << close);
    return std::make_pair(k / k0, close);
  };
  const auto [grown, clumped] = report(tension, "density 0.9 (tension)");
  const auto [grown_p, clumped_p] = report(pressure, "density 1.1 (compression)");
  const auto [grown_r, clumped_r] = report(remedied, "density 0.9 with artificial stress");
  // Measured: in tension the noise grows exponentially (e-folding ~3 time units) to a kinetic
  // energy 1.5e5 times the start by t = 55, and 0.48 of the particles have a neighbour nearer
  // than half a spacing; compressed, or in tension with the artificial stress, the kinetic
  // energy stays at the noise's (ratio 0.5-0.6 over 200 time units) and no pair comes close.
  // The bounds: growth by 1e3 against no growth beyond 10, clumps in a fifth of the particles
  // against none.
  BOOST_TEST(grown > 1e3);
  BOOST_TEST(clumped > 0.2);
  BOOST_TEST(grown_p < 10.0);
  BOOST_TEST(clumped_p == 0.0);
  BOOST_TEST(grown_r < 10.0);
  BOOST_TEST(clumped_r == 0.0);
}

namespace {
// The fastest growth rate of tension.toml's lattice by linearising its equations of motion about
// the stretched lattice, over the wave vectors its periodic box holds. Displacements
// xi_j = xi e^{i k x_j} give omega^2 xi = M(k) xi with
//   M = m^2 (c^2 / rho^2 - 2 p / rho^3) g g^T + (2 p m / rho^2) C + 2 c_s m C C,
//   g = sum_s grad w(s) sin(k . s),  C = sum_s H(s) (1 - cos(k . s)),
// the sums over one particle's lattice neighbours s, H the Hessian of Lucy's w: the first two
// terms are the SPAM motion equation's (Eq. 32b with the summation density; the sound-wave
// test in test_spam.cpp checks their longitudinal part), the third the surface energy's
// (Eq. 44, Phi = c_s sum |grad rho|^2, whose density gradients are m C xi). In tension (p < 0)
// the second is negative: the unstable modes are those with a negative eigenvalue, growing as
// e^{sigma t}, sigma^2 = -lambda_min. Returns the largest sigma.
double linear_growth_rate(Simulation<2>& s, double surface) {
  const sph::Lucy<2> w(3.0);
  double rho = 0.0;
  for (const auto& [name, values] : s.system.particle_arrays(0.0, s.state))
    if (name == "density") rho = values.front();
  const double m = s.system.mass(), p = rho * rho * rho - rho * rho, c2 = 3 * rho * rho - 2 * rho;  // rho0 = 1
  const Vec<2> L = s.system.box().hi - s.system.box().lo;
  std::vector<Vec<2>> near;
  for (std::size_t j = 1; j < s.state.particles(); ++j) {
    Vec<2> r = s.state.x().col(0) - s.state.x().col(Eigen::Index(j));
    for (int a = 0; a < 2; ++a) r[a] -= L[a] * std::round(r[a] / L[a]);
    if (r.norm() < 3.0) near.push_back(r);
  }
  double fastest = 0.0;
  for (int n1 = 0; n1 < 20; ++n1) {    // k = 2 pi (n1 / Lx, n2 / Ly): 400 modes, one per particle,
    for (int n2 = 0; n2 < 20; ++n2) {  // distinct modulo the triangular lattice's reciprocal one
      const Vec<2> k(2 * std::numbers::pi * n1 / L[0], 2 * std::numbers::pi * n2 / L[1]);
      Vec<2> g = Vec<2>::Zero();
      Eigen::Matrix2d C = Eigen::Matrix2d::Zero();
      for (const Vec<2>& r : near) {
        const double q = r.norm(), d = w.derivative(q), dd = w.second_derivative(q);
        const Vec<2> e = r / q;
        const Eigen::Matrix2d H = dd * e * e.transpose() + d / q * (Eigen::Matrix2d::Identity() - e * e.transpose());
        g += d * e * std::sin(k.dot(r));
        C += H * (1.0 - std::cos(k.dot(r)));
      }
      const Eigen::Matrix2d M = m * m * (c2 / (rho * rho) - 2 * p / (rho * rho * rho)) * g * g.transpose() +
                                2 * p * m / (rho * rho) * C + 2 * surface * m * C * C;
      const double lowest = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(M).eigenvalues()[0];
      if (lowest < 0.0) fastest = std::max(fastest, std::sqrt(-lowest));
    }
  }
  return fastest;
}
}  // namespace

// The tensile instability's growth against its linear rate (Swegle, Hicks & Attaway 1995 derive
// it for 1D SPH; here it is computed for this 2D lattice, above). tension.toml's noise (kT = 1e-8)
// seeds every mode; the kinetic energy then grows as e^{2 sigma t} once the fastest mode leads.
// Measured: the largest slope of ln K over 2 time units is 0.4658 against 2 sigma = 0.4742
// without the surface energy (-1.8%, at t = 28, just before the clumps saturate it), and 0.3334
// against 0.3498 with the case's (-4.7%, at t = 34: with it more modes grow at nearly the
// fastest rate, and the slope is their weighted mean). The measured slope approaches 2 sigma
// from below: allowed 3% (bare) and 6% (with the surface energy) below, 1% above. A pressure
// 10% off moves sigma by about 5% (sigma^2 is nearly proportional to -p); the surface energy
// moves it by 26%.
BOOST_AUTO_TEST_CASE(tension_grows_at_the_linear_rate, *boost::unit_test::label("long")) {
  for (const double surface : {0.0, 0.1}) {
    BOOST_TEST_CONTEXT("surface energy coefficient " << surface) {
      Simulation<2> s = app::build_simulation<2>(
          app::load_case(fs::path(SPAM_SOURCE_DIR) / "cases/column-spam-collapse/tension.toml",
                         {"stages.0.duration=40", "stages.0.thermo_interval=0.5", fmt::format("terms.1.coefficient={}", surface)})
              .root());
      const double sigma = linear_growth_rate(s, surface);
      Rows r;
      BOOST_REQUIRE(run(s, r).exit == "completed");
      double steepest = 0.0;
      for (std::size_t i = 0; i + 4 < r.rows.size(); ++i)
        steepest = std::max(steepest, std::log(r.rows[i + 4].kinetic / r.rows[i].kinetic) / (r.rows[i + 4].time - r.rows[i].time));
      BOOST_TEST_MESSAGE("steepest d ln K / dt " << steepest << " against 2 sigma = " << 2 * sigma << " (" << steepest / (2 * sigma) - 1 << ")");
      BOOST_TEST(steepest / (2 * sigma) > (surface > 0.0 ? 0.94 : 0.97));
      BOOST_TEST(steepest / (2 * sigma) < 1.01);
    }
  }
}
