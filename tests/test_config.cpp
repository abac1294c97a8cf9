// Case files: every bad input is an error naming file:line, the key and what was expected.
#define BOOST_TEST_MODULE config
#include <boost/test/unit_test.hpp>

#include <filesystem>
#include <fstream>

#include "spam/app/case_loader.hpp"
#include "spam/app/run_case.hpp"
#include "support.hpp"

using namespace spam;
namespace fs = std::filesystem;

namespace {

const std::string kChain = test::read_file(fs::path(SPAM_SOURCE_DIR) / "cases/harmonic-chain/case.toml");

// Writes `text` as a case file in a fresh directory and returns its path.
fs::path write_case(const std::string& text) {
  static int counter = 0;
  const fs::path dir = test::fresh_dir("spam-test-config-" + std::to_string(counter++));
  std::ofstream(dir / "case.toml") << text;
  return dir / "case.toml";
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  BOOST_REQUIRE_MESSAGE(at != std::string::npos, "the case file no longer contains " << from);
  return text.replace(at, from.size(), to);
}

// The 1-based line of the first occurrence of `needle` in `text`.
int line_of(const std::string& text, const std::string& needle) {
  const auto at = text.find(needle);
  BOOST_REQUIRE(at != std::string::npos);
  return 1 + int(std::count(text.begin(), text.begin() + std::ptrdiff_t(at), '\n'));
}

// The error message of building the case, or "" if it built.
std::string error_of(const std::string& text, const std::vector<std::string>& sets = {}) {
  try {
    app::check_case(app::load_case(write_case(text), sets));
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace

BOOST_AUTO_TEST_CASE(the_shipped_case_builds) {
  const CaseDocument doc = app::load_case(app::case_file(std::string(SPAM_SOURCE_DIR) + "/cases/harmonic-chain"), {});
  const Simulation<1> sim = app::build_simulation<1>(doc.root());
  BOOST_TEST(sim.state.particles() == 8u);
  BOOST_TEST(sim.stages.size() == 1u);
  BOOST_TEST(sim.stages[0].steps == 10240u);     // 102.4 / 0.01
  BOOST_TEST(sim.stages[0].thermo_every == 128u);  // 1.28 / 0.01
  BOOST_TEST(sim.integrator->name() == "rk4");
}

BOOST_AUTO_TEST_CASE(a_misspelled_table_is_an_error_with_its_line) {
  const std::string text = replaced(kChain, "[integrator]", "[integrater]");
  const std::string e = error_of(text);
  BOOST_TEST_MESSAGE(e);
  BOOST_TEST(contains(e, "case.toml:" + std::to_string(line_of(text, "[integrater]"))));
  BOOST_TEST(contains(e, "integrater"));
  BOOST_TEST(contains(e, "did you mean `integrator`"));
}

BOOST_AUTO_TEST_CASE(an_unknown_key_is_an_error_never_ignored) {
  const std::string text = replaced(kChain, "dt = 0.01", "dt = 0.01\nthermostat = \"nose-hoover\"");
  const std::string e = error_of(text);
  BOOST_TEST_MESSAGE(e);
  BOOST_TEST(contains(e, "case.toml:" + std::to_string(line_of(text, "thermostat ="))));
  BOOST_TEST(contains(e, "integrator.thermostat: unknown key"));
  BOOST_TEST(contains(e, "dt"));  // lists what the table takes
}

BOOST_AUTO_TEST_CASE(a_misspelled_required_key_gets_a_hint) {
  const std::string e = error_of(replaced(kChain, "stiffness = 1.0", "stifness = 1.0"));
  BOOST_TEST_MESSAGE(e);
  BOOST_TEST(contains(e, "terms[0].stifness: unknown key"));
  BOOST_TEST(contains(e, "did you mean `stiffness`"));
}

BOOST_AUTO_TEST_CASE(wrong_types_and_ranges_say_what_was_expected) {
  std::string e = error_of(replaced(kChain, "dt = 0.01", "dt = \"0.01\""));
  BOOST_TEST(contains(e, "integrator.dt: expected a number > 0, got a string"));
  e = error_of(replaced(kChain, "dt = 0.01", "dt = -0.01"));
  BOOST_TEST(contains(e, "integrator.dt: expected a number > 0, got -0.01"));
  e = error_of(replaced(kChain, "dt = 0.01", "dt = nan"));
  BOOST_TEST(contains(e, "integrator.dt: expected a finite number"));
  e = error_of(replaced(kChain, "count = 8", "count = 0"));
  BOOST_TEST(contains(e, "particles.count: expected an integer in [2, 1000000000000], got 0"));
  e = error_of(replaced(kChain, "count = 8", "count = 8.5"));
  BOOST_TEST(contains(e, "particles.count: expected an integer"));
  e = error_of(replaced(kChain, "type = \"rk4\"", "type = \"rk5\""));
  BOOST_TEST(contains(e, "integrator.type: expected one of gear, leapfrog, rk4, verlet, got \"rk5\""));
  e = error_of(replaced(kChain, "periodic = [false]", "periodic = [false, true]"));
  BOOST_TEST(contains(e, "box.periodic: expected an array of 1 booleans, got 2 elements"));
}

BOOST_AUTO_TEST_CASE(stage_lengths_must_be_whole_numbers_of_steps) {
  const std::string e = error_of(kChain, {"integrator.dt=0.03"});
  BOOST_TEST_MESSAGE(e);
  BOOST_TEST(contains(e, "stages[0].duration: expected a whole number (>= 1) of time steps dt = 0.03"));
}

BOOST_AUTO_TEST_CASE(groups_and_physics_are_checked) {
  std::string e = error_of(replaced(kChain, "groups = [\"first\", \"last\"]", "groups = [\"first\", \"edges\"]"));
  BOOST_TEST(contains(e, "terms[1].groups: no group named \"edges\"; this scene has all, first, interior, last"));
  e = error_of(replaced(kChain, "closed = false", "closed = true"));
  BOOST_TEST(contains(e, "terms[0].closed: a closed chain needs a periodic box"));
  e = error_of(kChain, {"case.dimension=2"});
  BOOST_TEST(contains(e, "particles.lattice: lattice \"chain\" is 1-dimensional, but case.dimension = 2"));
}

BOOST_AUTO_TEST_CASE(toml_syntax_errors_name_line_and_column) {
  const std::string text = replaced(kChain, "dt = 0.01", "dt = = 0.01");
  const std::string e = error_of(text);
  BOOST_TEST_MESSAGE(e);
  BOOST_TEST(contains(e, "case.toml:" + std::to_string(line_of(text, "dt = =")) + ":"));
  BOOST_TEST(contains(e, "TOML syntax error"));
}

BOOST_AUTO_TEST_CASE(set_overrides_go_through_the_same_validation) {
  {
    const CaseDocument doc = app::load_case(write_case(kChain), {"integrator.dt=0.04", "integrator.type=verlet", "stages.0.duration=12.8"});
    const Simulation<1> sim = app::build_simulation<1>(doc.root());
    BOOST_TEST(sim.integrator->name() == "verlet");  // a bare word is taken as a string
    BOOST_TEST(sim.stages[0].steps == 320u);
  }
  std::string e = error_of(kChain, {"integrator.dt=-1"});
  BOOST_TEST_MESSAGE(e);
  BOOST_TEST(contains(e, "--set integrator.dt=-1: integrator.dt: expected a number > 0, got -1"));
  e = error_of(kChain, {"integrater.dt=0.1"});
  BOOST_TEST(contains(e, "integrater: unknown key"));
  e = error_of(kChain, {"stages.3.duration=1"});
  BOOST_TEST(contains(e, "index 3 is past the end"));
  e = error_of(kChain, {"integrator.dt"});
  BOOST_TEST(contains(e, "expected dotted.key=value"));
}

BOOST_AUTO_TEST_CASE(a_missing_case_is_reported) {
  BOOST_CHECK_THROW(app::case_file("no/such/case"), ConfigError);
}

// [[initial]] type = "maxwell" with zero_momentum, exact and uniform components
// (benchmarks/lammps/hoover2d.toml, as LAMMPS's `velocity create`): the net momentum is zero to round-off (5000 velocities of order
// 0.7: sums to ~1e-12) and sum m v^2 = D N kT to round-off; without them, a sample of 5000 has
// momentum of order sqrt(N) and kT off by order 1/sqrt(N). An exact ramp is refused.
BOOST_AUTO_TEST_CASE(maxwell_velocities_can_start_at_rest_and_at_the_exact_temperature) {
  const std::string text = test::read_file(fs::path(SPAM_SOURCE_DIR) / "benchmarks/lammps/hoover2d.toml");
  const auto start = [](const std::string& t) { return app::build_simulation<2>(CaseDocument::parse(t, "hoover2d.toml").root()); };
  const Simulation<2> exact = start(text);
  const double n = double(exact.state.particles());
  BOOST_TEST(exact.state.v().rowwise().sum().norm() < 1e-11);
  BOOST_TEST(exact.state.v().squaredNorm() == 2.0 * n * 0.5, boost::test_tools::tolerance(1e-13));
  // The benchmark draws uniform components, as LAMMPS does: their kurtosis <v^4> / <v^2>^2 is
  // 9/5 (a Gaussian's is 3). The sample of 10000 components has a standard error of
  // sqrt((9 - 3.24) / 10000) = 0.024 on it: 0.1 is four of them.
  const auto kurtosis = [](const Simulation<2>& s) {
    const auto v = s.state.v().array();
    return (v.pow(4).mean()) / std::pow(v.square().mean(), 2);
  };
  BOOST_TEST(kurtosis(exact) == 1.8, boost::test_tools::tolerance(0.1 / 1.8));
  // Within the uniform range sqrt(3 kT), up to the exact rescaling (a factor 1 + O(N^-1/2)):
  BOOST_TEST(exact.state.v().array().abs().maxCoeff() <= std::sqrt(3.0 * 0.5) * 1.05);
  const Simulation<2> gaussian = start(replaced(text, "distribution = \"uniform\"", ""));
  BOOST_TEST(kurtosis(gaussian) == 3.0, boost::test_tools::tolerance(0.3 / 3.0));  // its standard error: sqrt(96/10000) ~ 0.1
  const Simulation<2> plain = start(replaced(replaced(text, "zero_momentum = true", ""), "exact = true", ""));
  BOOST_TEST(plain.state.v().rowwise().sum().norm() > 1.0);
  BOOST_TEST(std::abs(plain.state.v().squaredNorm() / (2.0 * n * 0.5) - 1.0) > 1e-4);
  BOOST_TEST(contains(error_of(replaced(text, "exact = true", "exact = true\ntemperature_last = 1.0")), "exact: an exact temperature needs a uniform one"));
}

// lattice = "fcc" (benchmarks/lammps/lj3d.toml at 4 x 4 x 4 cells): 4 particles a cell, the
// cell side a = (4 / density)^(1/3), and in the periodic box every particle has exactly the fcc
// lattice's 12 nearest neighbours at a / sqrt 2 and 6 next-nearest at a (exact lattice sums;
// distances to round-off).
BOOST_AUTO_TEST_CASE(fcc_lattice_has_twelve_nearest_neighbours) {
  const std::string text = test::read_file(fs::path(SPAM_SOURCE_DIR) / "benchmarks/lammps/lj3d.toml");
  const Simulation<3> sim = app::build_simulation<3>(CaseDocument::parse(replaced(text, "cells = [20, 20, 20]", "cells = [4, 4, 4]"), "lj3d.toml").root());
  BOOST_TEST(sim.state.particles() == 256u);
  const double a = std::cbrt(4.0 / 0.8442);
  BOOST_TEST(sim.system.box().length()[0] == 4 * a, boost::test_tools::tolerance(1e-14));
  const auto x = sim.state.x();
  for (Eigen::Index i = 0; i < x.cols(); ++i) {
    int nearest = 0, next = 0;
    for (Eigen::Index j = 0; j < x.cols(); ++j) {
      const double r = sim.system.box().minimum_image(Vec<3>(x.col(i) - x.col(j))).norm();
      nearest += std::abs(r - a / std::sqrt(2.0)) < 1e-12;
      next += std::abs(r - a) < 1e-12;
    }
    BOOST_TEST(nearest == 12);
    BOOST_TEST(next == 6);
  }
  BOOST_TEST(contains(error_of(replaced(text, "density = 0.8442", "density = 0.8442\nspacing = 1.0")), "either spacing"));
}
