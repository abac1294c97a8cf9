// cases/column-spam-equilibrium (Sec. X, Fig. 12), the 500-particle column (small.toml): the
// equilibrated SPAM density profile against the exact hydrostatic solution for the same
// equation of state, P = rho^3 - rho^2, solved here: dP/dy = -rho g, i.e.
// drho/dy = -rho g / P'(rho) = -g / (3 rho - 2), from the free surface (P = 0, rho = 1) down,
// with the height H fixed by the mass per unit width, int_0^H rho dy = N m / W.
#define BOOST_TEST_MODULE column_spam
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <filesystem>

#include "spam/app/case_loader.hpp"
#include "spam/app/run_case.hpp"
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

BOOST_AUTO_TEST_CASE(equilibrium_profile_is_hydrostatic) {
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

  std::istringstream csv(test::read_file(out / "profile.csv"));
  std::string line;
  std::getline(csv, line);
  BOOST_REQUIRE(line == "y,density,samples");
  double worst = 0.0, top = 0.0, mean = 0.0;
  int bins = 0;
  while (std::getline(csv, line)) {
    double y, rho, n;
    BOOST_REQUIRE(std::sscanf(line.c_str(), "%lf,%lf,%lf", &y, &rho, &n) == 3);
    top = std::max(top, y);
    // The interior: a kernel range h above the reflecting floor (where the summation density
    // lacks the neighbours below: the first bin is 6% low) and 2h below the free surface (whose
    // density deficit reaches a kernel range in, and whose tension pulls on the layer beneath).
    if (y < h || y > H - 2 * h) continue;
    const double e = rho / exact.at_depth(H - y) - 1.0;
    worst = std::max(worst, std::abs(e));
    mean += e;
    ++bins;
  }
  mean /= bins;
  BOOST_TEST_MESSAGE("relative profile error in " << bins << " interior bins: mean " << mean << ", largest " << worst << "; top bin at " << top);
  // Measured: mean -1.1%, largest 2.3% (just below the surface layer), growing smoothly from
  // -0.5% at the floor; SPAM's density sum over an irregular, layered arrangement is biased low
  // by about a percent. Allowed: 1.5% on the mean, 3% anywhere in the interior.
  BOOST_TEST(bins > 25);
  BOOST_TEST(std::abs(mean) < 0.015);
  BOOST_TEST(worst < 0.03);
  BOOST_TEST(std::abs(top - H) < h);  // the free surface where the exact column ends
}
