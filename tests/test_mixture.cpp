// Several particle types with their own Lennard-Jones coefficients (md/pair_mixture.hpp), as
// LAMMPS's pair_coeff I J and pair_modify mix set them: the Kob-Andersen binary mixture (Kob &
// Andersen, Phys. Rev. E 51, 4626 (1995): epsilon_AB = 1.5, sigma_AB = 0.8, epsilon_BB = 0.5,
// sigma_BB = 0.88, every pair cut at 2.5 sigma_ij) and the two mixing rules, against a brute-force
// sum over all pairs written out here.
#define BOOST_TEST_MODULE mixture
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <map>
#include <string>

#include "spam/app/case_loader.hpp"
#include "spam/core/config.hpp"
#include "support.hpp"

using namespace spam;

namespace {

// A periodic cube of side 6.4 with 216 particles: an fcc region of group A with every fifth site
// given to group B (80:20), nudged off the lattice by a Maxwell step so that all distances vary.
std::string mixture(const std::string& pair_table) {
  return R"(
[[particles]]
group = "A"
spacing = 1.6
region = { type = "box", lo = [0.0, 0.0, 0.0], hi = [6.4, 6.4, 3.2] }
lattice = "fcc"
[[particles]]
group = "B"
spacing = 1.6
region = { type = "box", lo = [0.0, 0.0, 3.2], hi = [6.4, 6.4, 6.4] }
lattice = "fcc"
[box]
periodic = [true, true, true]
lo = [0.0, 0.0, 0.0]
hi = [6.4, 6.4, 6.4]
[[initial]]
type = "maxwell"
temperature = 1.0
seed = 2
[integrator]
type = "verlet"
dt = 0.002
[[stages]]
name = "mix"
duration = 0.2
thermo_interval = 0.2
)" + pair_table;
}

struct Coefficients {
  double epsilon, sigma, cutoff;
};

// The energy of the state by a direct sum over every pair (minimum image), each pair's
// Lennard-Jones truncated and shifted at its own cutoff.
double brute_force(const Simulation<3>& s, const std::map<std::string, Coefficients>& by_pair) {
  const auto& p = s.system.particles();
  const Vec<3> L = s.system.box().hi - s.system.box().lo;
  double u = 0.0;
  const auto lj = [](const Coefficients& c, double r) { return 4 * c.epsilon * (std::pow(c.sigma / r, 12) - std::pow(c.sigma / r, 6)); };
  for (std::size_t i = 0; i < s.state.particles(); ++i) {
    for (std::size_t j = i + 1; j < s.state.particles(); ++j) {
      Vec<3> d = s.state.x().col(Eigen::Index(i)) - s.state.x().col(Eigen::Index(j));
      for (int a = 0; a < 3; ++a) d[a] -= L[a] * std::round(d[a] / L[a]);
      std::string gi = p.group_names[std::size_t(p.group[i])], gj = p.group_names[std::size_t(p.group[j])];
      if (gj < gi) std::swap(gi, gj);
      const Coefficients& c = by_pair.at(gi + gj);
      const double r = d.norm();
      if (r < c.cutoff) u += lj(c, r) - lj(c, c.cutoff);
    }
  }
  return u;
}

}  // namespace

// Kob-Andersen with its unlike pair given (`pairs`), and the two mixing rules of the like pairs:
// the term's energy is the brute-force sum's to round-off (1e-12 relative), at the start (a pass
// over the pairs) and after 100 steps of motion (so that the neighbour list's group pairing is
// exercised on a changed configuration), there read from what the last step's force loops
// tallied for the run's last thermo row (System::tally_evaluations).
BOOST_AUTO_TEST_CASE(mixture_energies_are_the_pairwise_sums) {
  const std::string types = R"(
[[terms]]
type = "pair"
potential = "lennard_jones"
[[terms.types]]
group = "A"
epsilon = 1.0
sigma = 1.0
[[terms.types]]
group = "B"
epsilon = 0.5
sigma = 0.88
)";
  struct Variant {
    std::string name, extra;
    Coefficients ab;
  };
  const std::vector<Variant> variants = {
      {"Kob-Andersen", "[[terms.pairs]]\nbetween = [\"A\", \"B\"]\nepsilon = 1.5\nsigma = 0.8\n", {1.5, 0.8, 2.0}},
      {"geometric", "", {std::sqrt(0.5), std::sqrt(0.88), std::sqrt(2.5 * 2.2)}},
      {"arithmetic", "mixing = \"arithmetic\"\n", {std::sqrt(0.5), 0.94, 2.35}},
  };
  for (const Variant& v : variants) {
    BOOST_TEST_CONTEXT(v.name) {
      // `mixing` belongs to the term's table, before its sub-tables.
      std::string table = types;
      table.insert(table.find("[[terms.types]]"), v.name == "arithmetic" ? v.extra : "");
      if (v.name == "Kob-Andersen") table += v.extra;
      Simulation<3> s = test::case_from_text<3>("mixture", mixture(table));
      const std::map<std::string, Coefficients> by_pair{{"AA", {1.0, 1.0, 2.5}}, {"AB", v.ab}, {"BB", {0.5, 0.88, 2.2}}};
      const double u0 = s.system.potential_energy(0.0, s.state), e0 = brute_force(s, by_pair);
      Observer<3> none;
      BOOST_REQUIRE(run(s, none).exit == "completed");
      const std::size_t reads = s.system.tallies_read();
      const double u1 = s.system.potential_energy(0.0, s.state), e1 = brute_force(s, by_pair);
      BOOST_TEST(s.system.tallies_read() == reads + 1);  // u1 from the tally
      BOOST_TEST_MESSAGE(v.name << ": energy " << u0 << " against " << e0 << "; after 100 steps " << u1 << " against " << e1);
      BOOST_TEST(u0 == e0, boost::test_tools::tolerance(1e-12));
      BOOST_TEST(u1 == e1, boost::test_tools::tolerance(1e-12));
    }
  }
}

// Every group with particles needs coefficients; a pair may only name the mixture's types; the
// single-type keys do not mix with `types`.
BOOST_AUTO_TEST_CASE(an_incomplete_mixture_is_refused) {
  const auto message = [](const std::string& table) {
    try {
      test::case_from_text<3>("refused", mixture(table));
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string head = "[[terms]]\ntype = \"pair\"\npotential = \"lennard_jones\"\n";
  BOOST_TEST(message(head + "[[terms.types]]\ngroup = \"A\"\n").find("group B has particles but no coefficients") != std::string::npos);
  BOOST_TEST(message(head + "[[terms.types]]\ngroup = \"A\"\n[[terms.types]]\ngroup = \"C\"\n").find("no group named \"C\"") != std::string::npos);
  BOOST_TEST(message(head + "sigma = 1.0\n[[terms.types]]\ngroup = \"A\"\n[[terms.types]]\ngroup = \"B\"\n").find("not here") != std::string::npos);
}
