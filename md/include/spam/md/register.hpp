#pragma once
// md/ terms, step operations and diagnostics, keyed by their case-file names.
#include <memory>
#include <algorithm>
#include <numbers>
#include <span>
#include <string>

#include <fmt/format.h>

#include "spam/core/term_registry.hpp"
#include "spam/md/chain_profile.hpp"
#include "spam/md/close_pairs.hpp"
#include "spam/md/diffusion.hpp"
#include "spam/md/column.hpp"
#include "spam/md/expansion_entropy.hpp"
#include "spam/md/gravity.hpp"
#include "spam/md/harmonic_bonds.hpp"
#include "spam/md/heat_current.hpp"
#include "spam/md/table_potential.hpp"
#include "spam/md/pair_mixture.hpp"
#include "spam/md/langevin.hpp"
#include "spam/md/mixing.hpp"
#include "spam/md/momentum.hpp"
#include "spam/md/velocity_mode.hpp"
#include "spam/md/pair_force.hpp"
#include "spam/md/per_atom.hpp"
#include "spam/md/pressure.hpp"
#include "spam/md/structure.hpp"
#include "spam/md/temperature.hpp"
#include "spam/md/tether.hpp"
#include "spam/md/thermostats.hpp"
#include "spam/md/velocity_rescale.hpp"

namespace spam::md {

namespace detail {
inline Feedback feedback(const ConfigTable& t) {
  return t.choice_or("form", "scaled", {"scaled", "plain"}) == "scaled" ? Feedback::scaled : Feedback::plain;
}
// A variable name: `name` if given, else the term's type and its groups ("zeta_ends").
inline std::string variable(const ConfigTable& t, const std::string& stem) {
  std::string fallback = stem;
  for (const auto& g : t.strings("groups")) fallback += "_" + g;
  return t.string_or("name", fallback);
}
// The pairs a term or diagnostic acts on: `between` = [A, B] (one particle in each), or within
// `groups`, or every pair.
template <int D>
std::pair<GroupSelector, GroupSelector> pair_groups(const ConfigTable& t, const Scene<D>& s) {
  if (t.has("between")) {
    const std::vector<std::string> two = t.strings("between");
    if (two.size() != 2) t.fail("between", "expected two group names");
    for (const auto& n : two) {
      if (n != "all" && std::find(s.particles.group_names.begin(), s.particles.group_names.end(), n) == s.particles.group_names.end())
        t.fail("between", "no group named \"" + n + "\"");
    }
    return {GroupSelector(s.particles, std::span(two).first(1)), GroupSelector(s.particles, std::span(two).last(1))};
  }
  if (t.has("groups")) {
    const GroupSelector g = select_groups(t, s);
    return {g, g};
  }
  return {};
}
// A Lennard-Jones mixture (pair_mixture.hpp): `types`, an array of tables, each a group with
// its like pairs' epsilon, sigma and cutoff (default 2.5 sigma); `mixing` ("geometric", the
// default, or "arithmetic") for the unlike pairs; `pairs`, an array of tables, each `between`
// two groups with its own epsilon, sigma and cutoff (default 2.5 of its sigma where it gives
// one, else the mixed cutoff), in place of the mixed ones.
template <int D>
std::unique_ptr<Term<D>> lennard_jones_mixture(const ConfigTable& t, const Scene<D>& s) {
  for (const char* key : {"epsilon", "sigma", "cutoff", "groups", "between"})
    if (t.has(key)) t.fail(key, "a mixture gives its coefficients in `types` and `pairs`, not here");
  struct Like {
    std::string group;
    double epsilon, sigma, cutoff;
  };
  std::vector<Like> like;
  const std::vector<ConfigTable> types = t.tables("types");
  for (const ConfigTable& k : types) {
    const std::string g = k.string("group");
    if (std::find(s.particles.group_names.begin(), s.particles.group_names.end(), g) == s.particles.group_names.end())
      k.fail("group", "no group named \"" + g + "\"");
    for (const Like& l : like)
      if (l.group == g) k.fail("group", "group " + g + " has its coefficients already");
    const double sigma = k.number_or("sigma", 1.0, Range::positive());
    like.push_back({g, k.number_or("epsilon", 1.0, Range::positive()), sigma, k.number_or("cutoff", 2.5 * sigma, Range::positive())});
    k.finish();
  }
  for (std::size_t k = 0; k < s.particles.group_names.size(); ++k) {
    const std::string& g = s.particles.group_names[k];
    const bool given = std::any_of(like.begin(), like.end(), [&](const Like& l) { return l.group == g; });
    const bool used = std::find(s.particles.group.begin(), s.particles.group.end(), std::int32_t(k)) != s.particles.group.end();
    if (!given && used) t.fail("types", "group " + g + " has particles but no coefficients (every pair of the mixture needs them, as LAMMPS's pair_coeff)");
  }
  const bool arithmetic = t.choice_or("mixing", "geometric", {"geometric", "arithmetic"}) == "arithmetic";
  const auto distance = [&](double a, double b) { return arithmetic ? 0.5 * (a + b) : std::sqrt(a * b); };
  struct Unlike {
    std::size_t i, j;
    double epsilon, sigma, cutoff;
  };
  std::vector<Unlike> pairs;
  for (std::size_t i = 0; i < like.size(); ++i)
    for (std::size_t j = i; j < like.size(); ++j)
      pairs.push_back({i, j, std::sqrt(like[i].epsilon * like[j].epsilon), distance(like[i].sigma, like[j].sigma),
                       distance(like[i].cutoff, like[j].cutoff)});
  if (t.has("pairs")) {
    for (const ConfigTable& k : t.tables("pairs")) {
      const std::vector<std::string> two = k.strings("between");
      const auto index = [&](const std::string& g) {
        for (std::size_t q = 0; q < like.size(); ++q)
          if (like[q].group == g) return q;
        k.fail("between", "group " + g + " is not one of the mixture's types");
      };
      if (two.size() != 2) k.fail("between", "expected two group names");
      const std::size_t i = std::min(index(two[0]), index(two[1])), j = std::max(index(two[0]), index(two[1]));
      for (Unlike& u : pairs) {
        if (u.i != i || u.j != j) continue;
        u.epsilon = k.number_or("epsilon", u.epsilon, Range::positive());
        const bool sigma_given = k.has("sigma");
        u.sigma = k.number_or("sigma", u.sigma, Range::positive());
        u.cutoff = k.number_or("cutoff", sigma_given ? 2.5 * u.sigma : u.cutoff, Range::positive());
      }
      k.finish();
    }
  }
  std::vector<std::unique_ptr<Term<D>>> parts;
  for (const Unlike& u : pairs) {
    const std::vector<std::string> a{like[u.i].group}, b{like[u.j].group};
    parts.push_back(std::make_unique<PairForce<D, LennardJones>>("pair_lennard_jones", LennardJones(u.epsilon, u.sigma, u.cutoff),
                                                                 GroupSelector(s.particles, std::span(a)), GroupSelector(s.particles, std::span(b))));
  }
  return std::make_unique<PairMixture<D>>(std::move(parts));
}

}  // namespace detail

template <int D>
void register_terms(TermRegistry<D>& r) {
  // Springs along the lattice's bonds (Eq. 8); `closed` adds the bond last -- first through a
  // periodic box (the periodic chain of Eq. 10).
  r.add("harmonic_bonds", [](const ConfigTable& t, const Scene<D>& s) -> std::unique_ptr<Term<D>> {
    const double stiffness = t.number_or("stiffness", 1.0, Range::positive());
    const double length = t.number_or("length", 1.0, Range::positive());
    const bool closed = t.boolean_or("closed", false);
    if (closed && !s.box.periodic[0]) t.fail("closed", "a closed chain needs a periodic box along x (box.periodic)");
    if (s.bonds.empty()) t.fail("type", "the lattice of this case has no bonds");
    std::vector<typename HarmonicBonds<D>::Bond> bonds(s.bonds.begin(), s.bonds.end());
    if (closed) bonds.push_back({s.particles.size() - 1, 0});
    return std::make_unique<HarmonicBonds<D>>(std::move(bonds), stiffness, length);
  });
  // A pair potential over the shared neighbour list: potential = "hoover" (Eq. 27), "lucy"
  // (Eq. 18), "lennard_jones". Pairs within `groups`, or `between` two groups (one particle in
  // each), or every pair.
  r.add("pair", [](const ConfigTable& t, const Scene<D>& s) -> std::unique_ptr<Term<D>> {
    auto [a, b] = detail::pair_groups(t, s);
    const std::string p = t.choice("potential", {"hoover", "lucy", "lennard_jones", "core", "table"});
    if (p == "hoover") return std::make_unique<PairForce<D, HooverPolynomial>>("pair_hoover", HooverPolynomial{}, a, b);
    if (p == "table") {  // LAMMPS's pair_style table format: `file` (relative to the case file), `keyword`
      const std::filesystem::path name = t.string("file");
      const std::filesystem::path file = name.is_absolute() ? name : std::filesystem::path(t.file()).parent_path() / name;
      std::shared_ptr<const PairTable> table;
      try {
        table = std::make_shared<const PairTable>(read_pair_table(file, t.string("keyword")));
      } catch (const std::runtime_error& e) {
        t.fail("file", e.what());
      }
      const double rc = t.number_or("cutoff", table->r.back(), Range::positive());
      if (!(rc > table->r.front() && rc <= table->r.back()))
        t.fail("cutoff", fmt::format("expected a cutoff within the table's rows, r = {} to {}", table->r.front(), table->r.back()));
      return std::make_unique<PairForce<D, TablePotential>>("pair_table", TablePotential(table, rc), a, b);
    }
    if (p == "core") {
      const CorePotential core{t.number_or("strength", 1.0, Range::positive()), t.number_or("sigma", 0.6, Range::positive())};
      return std::make_unique<PairForce<D, CorePotential>>("pair_core", core, a, b);
    }
    if (p == "lucy") {
      return std::make_unique<PairForce<D, LucyPotential<D>>>("pair_lucy", LucyPotential<D>(t.number("h", Range::positive())), a, b);
    }
    if (t.has("types")) return detail::lennard_jones_mixture<D>(t, s);
    const double sigma = t.number_or("sigma", 1.0, Range::positive());
    const LennardJones lj(t.number_or("epsilon", 1.0, Range::positive()), sigma,
                          t.number_or("cutoff", 2.5 * sigma, Range::positive()));
    return std::make_unique<PairForce<D, LennardJones>>("pair_lennard_jones", lj, a, b);
  });
  // Tethers to the lattice sites: power 4 is the phi^4 model (Eq. 13), power 2 a harmonic well.
  r.add("tether", [](const ConfigTable& t, const Scene<D>& s) -> std::unique_ptr<Term<D>> {
    const GroupSelector g = t.has("groups") ? select_groups(t, s) : GroupSelector{};
    const double k = t.number_or("stiffness", 1.0, Range::positive());
    const int power = int(t.integer_or("power", 4, Range::between(2, 8)));
    return std::make_unique<Tether<D>>(s.sites, k, power, g);
  });
  r.add("gravity", [](const ConfigTable& t, const Scene<D>&) -> std::unique_ptr<Term<D>> {
    return std::make_unique<Gravity<D>>(Eigen::Map<const Vec<D>>(t.numbers("acceleration", D).data()));
  });
  // Friction -p / tau (Eq. 24).
  r.add("friction", [](const ConfigTable& t, const Scene<D>& s) -> std::unique_ptr<Term<D>> {
    const GroupSelector g = t.has("groups") ? select_groups(t, s) : GroupSelector{};
    return std::make_unique<Friction<D>>(t.number("tau", Range::positive()), g);
  });
  // Nose-Hoover (Eqs. 3 and 16).
  r.add("nose_hoover", [](const ConfigTable& t, const Scene<D>& s) -> std::unique_ptr<Term<D>> {
    const GroupSelector g = select_groups(t, s);
    return std::make_unique<NoseHoover<D>>(detail::variable(t, "zeta"), t.number("temperature", Range::positive()),
                                           t.number_or("tau", 1.0, Range::positive()), detail::feedback(t), g, count(s.particles, g));
  });
  // The configurational thermostat (Eqs. 6 and 17).
  r.add("configurational_thermostat", [](const ConfigTable& t, const Scene<D>& s) -> std::unique_ptr<Term<D>> {
    const GroupSelector g = select_groups(t, s);
    return std::make_unique<ConfigurationalThermostat<D>>(detail::variable(t, "zeta"), t.number("temperature", Range::positive()),
                                                          t.number_or("tau", 1.0, Range::positive()), detail::feedback(t), g,
                                                          count(s.particles, g));
  });
}

template <int D>
void register_operations(OperationRegistry<D>& r) {
  // Velocity rescaling to a kinetic temperature (Eq. 28).
  r.add("rescale", [](const ConfigTable& t, const Scene<D>& s) -> std::unique_ptr<StepOperation<D>> {
    const GroupSelector g = t.has("groups") ? select_groups(t, s) : GroupSelector{};
    return std::make_unique<VelocityRescale<D>>(t.number("temperature", Range::positive()), g);
  });
  // A Langevin thermostat: the exact Ornstein-Uhlenbeck velocity update after every step.
  r.add("langevin", [](const ConfigTable& t, const Scene<D>& s) -> std::unique_ptr<StepOperation<D>> {
    const GroupSelector g = t.has("groups") ? select_groups(t, s) : GroupSelector{};
    return std::make_unique<Langevin<D>>(t.number("temperature", Range::positive()), t.number("damping", Range::positive()),
                                         std::uint64_t(t.integer_or("seed", 1, Range::at_least(0))), g);
  });
}

template <int D>
void register_diagnostics(DiagnosticRegistry<D>& r, const System<D>& system) {
  // Temperature profiles and heat current along a chain (Sec. IV); needs the harmonic_bonds term.
  const auto bonds_of = [&system](const ConfigTable& t) -> const HarmonicBonds<D>& {
    for (const Term<D>* term : system.terms())
      if (const auto* bonds = dynamic_cast<const HarmonicBonds<D>*>(term)) return *bonds;
    t.fail("type", fmt::format("{} needs a harmonic_bonds term", t.string("type")));
  };
  r.add("chain_profile", [bonds_of](const ConfigTable& t, const Scene<D>&) -> std::unique_ptr<Diagnostic<D>> {
    return std::make_unique<ChainProfile<D>>(bonds_of(t), t.number_or("start", 0.0, Range::non_negative()),
                                             std::uint64_t(t.integer_or("every", 10, Range::at_least(1))),
                                             t.string_or("file", "profile.csv"));
  });
  // The heat current along a chain and its Green-Kubo conductivity; needs the harmonic_bonds term.
  r.add("heat_current", [bonds_of](const ConfigTable& t, const Scene<D>&) -> std::unique_ptr<Diagnostic<D>> {
    if (D != 1) t.fail("type", "heat_current is the current along a chain: a case of dimension 1");
    return std::make_unique<HeatCurrent<D>>(bonds_of(t), t.number_or("start", 0.0, Range::non_negative()), t.number("window", Range::positive()),
                                            std::uint64_t(t.integer_or("every", 10, Range::at_least(1))),
                                            t.string_or("file", "heat_current.csv"));
  });
  // Height and lateral reach of a column under gravity (D >= 2).
  r.add("column", [](const ConfigTable& t, const Scene<D>& s) -> std::unique_ptr<Diagnostic<D>> {
    if constexpr (D >= 2) {
      return std::make_unique<ColumnShape<D>>(0.5 * (s.box.lo[0] + s.box.hi[0]));
    } else {
      t.fail("type", "a column needs two or three dimensions");
    }
  });
  // The front of a spreading body along an axis (a dam break's surge front).
  r.add("front", [](const ConfigTable& t, const Scene<D>& scene) -> std::unique_ptr<Diagnostic<D>> {
    const int axis = int(t.integer_or("axis", 0, Range::between(0, D - 1)));
    const int direction = t.choice_or("direction", "positive", {"positive", "negative"}) == "positive" ? 1 : -1;
    const double q = t.number_or("quantile", 1.0, Range::between(0.0, 1.0));
    return std::make_unique<Front<D>>(t.string_or("column", "front_position"), axis, direction, q,
                                      t.has("groups") ? select_groups(t, scene) : GroupSelector{});
  });
  // Entropy change of the free expansion (Sec. V, Eq. 23): needs the Lucy pair term's list.
  r.add("expansion_entropy", [&system](const ConfigTable& t, const Scene<D>&) -> std::unique_ptr<Diagnostic<D>> {
    const double h = t.number("h", Range::positive());
    if (!system.neighbours() || system.neighbours()->cutoff() < h) t.fail("h", "expected a range covered by a pair term's cutoff");
    std::array<std::size_t, D> cells{};
    const std::vector<double> c = t.numbers("cells", D, Range::between(1, 1e5));
    for (int a = 0; a < D; ++a) cells[a] = std::size_t(c[std::size_t(a)]);
    return std::make_unique<ExpansionEntropy<D>>(h, cells);
  });
  // Mixing of the free-expansion streams (Fig. 10): the fraction of particles nearer to another
  // periodic image of the source square, centred at `centre`, than to their own.
  r.add("mixing", [](const ConfigTable& t, const Scene<D>&) -> std::unique_ptr<Diagnostic<D>> {
    return std::make_unique<StreamMixing<D>>(Eigen::Map<const Vec<D>>(t.numbers("centre", D).data()));
  });
  // The fraction of particles with a neighbour nearer than `distance` (strings, Sec. X).
  r.add("close_pairs", [&system](const ConfigTable& t, const Scene<D>&) -> std::unique_ptr<Diagnostic<D>> {
    const double d = t.number("distance", Range::positive());
    if (!system.neighbours() || system.neighbours()->cutoff() < d) t.fail("distance", "expected a distance within a term's cutoff");
    return std::make_unique<ClosePairs<D>>(d);
  });
  // A Fourier mode of the velocity and its frequency (standing waves).
  r.add("velocity_mode", [](const ConfigTable& t, const Scene<D>&) -> std::unique_ptr<Diagnostic<D>> {
    const Vec<D> k = Eigen::Map<const Vec<D>>(t.numbers("wavevector", D).data());
    if (!(k.norm() > 0.0)) t.fail("wavevector", "expected a nonzero wavevector");
    return std::make_unique<VelocityMode<D>>(k, int(t.integer("component", Range::between(0, D - 1))));
  });
  // The kinetic, potential and total energy per particle (LAMMPS's normalised thermo output).
  r.add("energy_per_atom", [](const ConfigTable&, const Scene<D>&) -> std::unique_ptr<Diagnostic<D>> {
    return std::make_unique<EnergyPerAtom<D>>();
  });
  // Total momentum and internal (centre-of-mass-free) energy.
  r.add("momentum", [](const ConfigTable&, const Scene<D>&) -> std::unique_ptr<Diagnostic<D>> { return std::make_unique<Momentum<D>>(); });
  // The pressure tensor (kinetic part and the virial of the interparticle forces) over the
  // box's volume or `volume`; `per_particle` puts each particle's share into the frames.
  r.add("pressure", [&system](const ConfigTable& t, const Scene<D>& s) -> std::unique_ptr<Diagnostic<D>> {
    const double volume = t.has("volume") ? t.number("volume", Range::positive()) : s.box.length().prod();
    const bool per_particle = t.boolean_or("per_particle", false);
    try {
      return std::make_unique<PressureTensor<D>>(system, volume, per_particle);
    } catch (const std::invalid_argument& e) {
      t.fail("type", e.what());
    }
  });
  // The radial distribution function of `between` = [A, B] (B around A), or within `groups`,
  // time-averaged from `start` every `every` steps, to OUT/<file>.
  r.add("rdf", [&system](const ConfigTable& t, const Scene<D>& s) -> std::unique_ptr<Diagnostic<D>> {
    const double r_max = t.number("r_max", Range::positive());
    if (!system.neighbours() || system.neighbours()->cutoff() < r_max)
      t.fail("r_max", fmt::format("expected a range within a pair term's cutoff ({})", system.neighbours() ? system.neighbours()->cutoff() : 0.0));
    auto [a, b] = detail::pair_groups(t, s);
    return std::make_unique<RadialDistribution<D>>(r_max, std::size_t(t.integer_or("bins", 100, Range::between(1, 1e6))),
                                                   t.number_or("start", 0.0, Range::non_negative()),
                                                   std::uint64_t(t.integer_or("every", 10, Range::at_least(1))), a, b,
                                                   t.string_or("file", "rdf.csv"));
  });
  // Mean squared displacement, velocity autocorrelation and the diffusion coefficient of a
  // group, from one time origin at `start`, and with a `window` over many origins.
  r.add("diffusion", [](const ConfigTable& t, const Scene<D>& s) -> std::unique_ptr<Diagnostic<D>> {
    const GroupSelector g = t.has("groups") ? select_groups(t, s) : GroupSelector{};
    std::string label;
    for (const auto& n : t.has("groups") ? t.strings("groups") : std::vector<std::string>{"all"}) label += (label.empty() ? "" : "_") + n;
    typename Diffusion<D>::Window w;
    w.length = t.number_or("window", 0.0, Range::non_negative());
    for (const char* k : {"every", "origins", "file"})
      if (w.length == 0.0 && t.has(k)) t.fail(k, "expected with a correlation window (diagnostics.window, a time > 0)");
    if (w.length > 0.0) {
      w.every = std::uint64_t(t.integer_or("every", 1, Range::at_least(1)));
      w.origins = std::uint64_t(t.integer_or("origins", 10 * w.every, Range::at_least(1)));
      w.file = t.string_or("file", "diffusion.csv");
    }
    return std::make_unique<Diffusion<D>>(label, g, t.number_or("start", 0.0, Range::non_negative()), w);
  });
  // Kinetic and configurational temperature of a group, as thermo columns.
  r.add("temperature", [](const ConfigTable& t, const Scene<D>& s) -> std::unique_ptr<Diagnostic<D>> {
    const GroupSelector g = select_groups(t, s);
    std::string label;
    for (const auto& n : t.strings("groups")) label += (label.empty() ? "" : "_") + n;
    return std::make_unique<GroupTemperature<D>>(label, g);
  });
}

}  // namespace spam::md
