// The tabulated pair potential (md/table_potential.hpp), in LAMMPS's `pair_style table` format,
// against the analytic potential it tabulates (Hoover's Eq. 27): its interpolation order, its
// force as minus its energy's derivative, a run beside the analytic one, and its refusals.
#define BOOST_TEST_MODULE table_potential
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <fmt/format.h>

#include "spam/app/case_loader.hpp"
#include "spam/md/table_potential.hpp"
#include "support.hpp"

using namespace spam;
namespace fs = std::filesystem;

namespace {

// Writes Eq. 27 as a LAMMPS table: `rows` rows evenly in r (R keyword) from 0.2 to sqrt 2, as
// benchmarks/lammps/make_table.sh does for LAMMPS.
fs::path hoover_table(const std::string& name, int rows) {
  const fs::path file = test::fresh_dir("spam-test-table-" + name) / "hoover.table";
  std::ofstream out(file);
  const double lo = 0.2, rc = std::sqrt(2.0);
  out << "# Hoover & Hoover (2008), Eq. 27\n\nHOOVER\n" << fmt::format("N {} R {:.17g} {:.17g}\n\n", rows, lo, rc);
  for (int i = 1; i <= rows; ++i) {
    const double r = i == rows ? rc : lo + (rc - lo) * (i - 1) / (rows - 1), s = 2.0 - r * r;
    out << fmt::format("{} {:.17g} {:.17g} {:.17g}\n", i, r, std::pow(s, 8) - 2 * std::pow(s, 4), 16.0 * r * (std::pow(s, 7) - std::pow(s, 3)));
  }
  return file;
}

struct Errors {
  double energy = 0.0, force = 0.0;
};

// The largest errors of the tabulated energy and radial force against Eq. 27 at 4000 random r.
Errors errors(const md::TablePotential& table) {
  const md::HooverPolynomial exact;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> r(0.2, std::sqrt(2.0));
  Errors e;
  for (int k = 0; k < 4000; ++k) {
    const double q = r(rng), r2 = q * q;
    const md::Pair a = table.evaluate(r2), b = exact.evaluate(r2);
    e.energy = std::max(e.energy, std::abs(a.energy - b.energy));
    e.force = std::max(e.force, std::abs(a.force_over_r - b.force_over_r) * q);
  }
  return e;
}

}  // namespace

// Cubic Hermite interpolation between rows h apart errs by at most h^4 max|phi''''| / 384 in the
// energy, and its derivative by O(h^3). Doubling the rows must cut the energy error 16-fold and
// the force error 8-fold: measured 15.9 and 8.0 from 400 to 800 rows (allowed 13-19 and 6.5-9.5).
// The error bound itself, sharp for the cubic Hermite interpolant (reached mid-row where phi''''
// is largest): max|phi''''| = 3.20e4 of Eq. 27 over r >= 0.2 (at r = 0.541), so that h = 1.52e-3
// at 800 rows gives 4.45e-10; measured 4.444e-10, at the bound as it should be (allowed 5% over
// it, for the sampled maximum of phi'''').
BOOST_AUTO_TEST_CASE(interpolation_is_fourth_order_in_the_energy) {
  const auto make = [](int rows) {
    auto t = std::make_shared<const md::PairTable>(md::read_pair_table(hoover_table(std::to_string(rows), rows), "HOOVER"));
    return md::TablePotential(t, std::sqrt(2.0));
  };
  const Errors coarse = errors(make(400)), fine = errors(make(800));
  BOOST_TEST_MESSAGE(fmt::format("400 rows: energy {:.3e}, force {:.3e}; 800 rows: energy {:.3e}, force {:.3e}; ratios {:.2f}, {:.2f}", coarse.energy,
                                 coarse.force, fine.energy, fine.force, coarse.energy / fine.energy, coarse.force / fine.force));
  BOOST_TEST(coarse.energy / fine.energy > 13.0);
  BOOST_TEST(coarse.energy / fine.energy < 19.0);
  BOOST_TEST(coarse.force / fine.force > 6.5);
  BOOST_TEST(coarse.force / fine.force < 9.5);
  const double h = (std::sqrt(2.0) - 0.2) / 799.0;
  BOOST_TEST(fine.energy < 1.05 * std::pow(h, 4) * 3.2023e4 / 384.0);
  BOOST_TEST(fine.energy > 0.5 * std::pow(h, 4) * 3.2023e4 / 384.0);  // and near it: the interpolant is the cubic Hermite
}

// The force is minus the interpolated energy's derivative: a central difference of the energy
// (step 1e-6) matches it within 1e-7 everywhere, across rows too. The difference's own error is
// its round-off, a few times 1e-16 |phi| / 1e-6, some 1e-8 where phi ~ 200 (measured 5.4e-8 at most), and
// its truncation, 1e-12 phi''' / 6, below 1e-8. The rows themselves are reproduced exactly.
BOOST_AUTO_TEST_CASE(force_is_minus_the_energy_gradient_and_rows_are_exact) {
  const auto t = std::make_shared<const md::PairTable>(md::read_pair_table(hoover_table("gradient", 300), "HOOVER"));
  const md::TablePotential table(t, std::sqrt(2.0));
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> r(0.21, 1.41);
  double worst = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const double q = r(rng), d = 1e-6;
    const double de = (table.evaluate((q + d) * (q + d)).energy - table.evaluate((q - d) * (q - d)).energy) / (2 * d);
    worst = std::max(worst, std::abs(-de - table.evaluate(q * q).force_over_r * q));
  }
  BOOST_TEST_MESSAGE("largest |F + dE/dr| " << worst);
  BOOST_TEST(worst < 1e-7);
  for (std::size_t i = 0; i + 1 < t->r.size(); i += 37) {
    const md::Pair p = table.evaluate(t->r[i] * t->r[i]);
    BOOST_TEST(p.energy == t->e[i], boost::test_tools::tolerance(1e-12));
    BOOST_TEST(p.force_over_r * t->r[i] == t->f[i], boost::test_tools::tolerance(1e-9));
  }
  BOOST_TEST(std::isnan(table.evaluate(0.19 * 0.19).energy));  // inside the first row: no value
  BOOST_TEST(table.evaluate(2.0001).energy == 0.0);             // beyond the cutoff: zero
}

// The case file's `potential = "table"` beside `potential = "hoover"`: a 2D Eq. 27 crystal at
// kT = 0.5 (cases/column-md's lattice, periodic) by Verlet for 2 time units. With 10000 rows
// (LAMMPS's benchmark table) the interpolation errs by ~1e-14 in the energy, so the trajectories
// agree to round-off amplified by the chaos over 200 steps (measured 6e-12; allowed 1e-9), and
// the tabulated run's energy wanders as the analytic one's does (Verlet's O(dt^2) excursion,
// 1.2e-3 of the total here: the two within 0.1% of each other).
BOOST_AUTO_TEST_CASE(a_tabulated_run_follows_the_analytic_one) {
  const fs::path file = hoover_table("run", 10000);
  const std::string body = R"(
[particles]
lattice = "triangular"
columns = 20
rows = 20
spacing = 1.0
[box]
periodic = [true, true]
lo = [0.0, -0.4330127018922193]
hi = [20.0, 16.887495373796554]
[[initial]]
type = "maxwell"
temperature = 0.5
seed = 4
[integrator]
type = "verlet"
dt = 0.01
[[stages]]
name = "run"
duration = 2.0
thermo_interval = 0.1
)";
  Simulation<2> analytic = test::case_from_text<2>("analytic", body + "[[terms]]\ntype = \"pair\"\npotential = \"hoover\"\n");
  Simulation<2> tabulated = test::case_from_text<2>(
      "tabulated", body + fmt::format("[[terms]]\ntype = \"pair\"\npotential = \"table\"\nfile = \"{}\"\nkeyword = \"HOOVER\"\n", file.string()));
  test::ThermoRows<2> a, b;
  BOOST_REQUIRE(run(analytic, a).exit == "completed");
  BOOST_REQUIRE(run(tabulated, b).exit == "completed");
  const double gap = (analytic.state.x() - tabulated.state.x()).cwiseAbs().maxCoeff();
  const auto drift = [](const test::ThermoRows<2>& r) {
    double d = 0.0;
    for (const auto& row : r.rows) d = std::max(d, std::abs(row.total() / r.rows.front().total() - 1.0));
    return d;
  };
  BOOST_TEST_MESSAGE("largest position difference " << gap << "; energy's largest excursion: tabulated " << drift(b) << ", analytic " << drift(a));
  BOOST_TEST(gap < 1e-9);
  BOOST_TEST(std::abs(drift(b) / drift(a) - 1.0) < 1e-3);
}

// A malformed table is refused with its file and line.
BOOST_AUTO_TEST_CASE(malformed_tables_are_refused_with_file_and_line) {
  const fs::path dir = test::fresh_dir("spam-test-bad-tables");
  const auto refused = [&](const std::string& text, const std::string& keyword = "T") {
    std::ofstream(dir / "t.table") << text;
    try {
      md::read_pair_table(dir / "t.table", keyword);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string where = (dir / "t.table").string();
  BOOST_TEST(refused("T\nN 2\n\n1 1.0 0 0\n2 2.0 0 0\n", "U") == where + ": no table named U");
  BOOST_TEST(refused("T\nN 3\n\n1 1.0 0 0\n2 2.0 0 0\n") == where + ": table T declares 3 rows and holds 2");
  BOOST_TEST(refused("T\nN 2\n\n1 2.0 0 0\n2 1.0 0 0\n") == where + ":5: expected r to increase, but 1 follows 2");
  BOOST_TEST(refused("T\nN 2 BITMAP 1 2\n\n1 1.0 0 0\n2 2.0 0 0\n").find(where + ":2: parameter \"BITMAP\"") == 0u);
  BOOST_TEST(refused("T\nN 2\n\n1 1.0 0\n2 2.0 0 0\n") == where + ":4: expected a row: index, r, energy, force (four numbers)");
  BOOST_TEST(refused("T\nN 2\n\n1 1.0 0 0\n3 2.0 0 0\n") == where + ":5: expected row 2, got index 3");
}
