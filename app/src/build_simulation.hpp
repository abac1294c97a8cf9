#pragma once
// build_simulation<D> (case_loader.hpp) and its helpers, for the three files that instantiate it,
// one dimension each (build_simulation_1d.cpp, _2d.cpp, _3d.cpp): every term of a dimension is
// instantiated there, the heaviest compilation of the project, so the three go to separate
// compiler processes (in parallel, and each within a third of the memory).
#include "spam/app/case_loader.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <unistd.h>
#include <numbers>
#include <random>
#include <set>

#include <fmt/format.h>

#include "spam/boundaries/register.hpp"
#include "spam/core/chaos.hpp"
#include "spam/core/fire.hpp"
#include "spam/core/integrators.hpp"
#include "spam/md/register.hpp"
#include "spam/sph/local_fields.hpp"
#include "spam/sph/register.hpp"
#include "particle_sets.hpp"

namespace spam::app {

namespace {

// A whole number of steps of length dt in `duration`, or a ConfigError at `key`.
std::uint64_t whole_steps(const ConfigTable& t, std::string_view key, double duration, double dt) {
  const double steps = duration / dt;
  const double rounded = std::round(steps);
  if (!(rounded <= 1e15)) t.fail(key, fmt::format("expected at most 1e15 time steps of dt = {}, got {} / {} = {:.3g}", dt, duration, dt, steps));
  if (rounded < 1.0 || std::abs(steps - rounded) > 1e-9 * std::max(1.0, rounded)) {
    t.fail(key, fmt::format("expected a whole number (>= 1) of time steps dt = {}, got {} / {} = {:.6g}", dt, duration, dt, steps));
  }
  return std::uint64_t(rounded);
}

template <int D>
void read_box(const std::optional<ConfigTable>& b, Box<D>& box) {
  if (!b) return;
  if (b->has("periodic")) {
    const std::vector<bool> per = b->booleans("periodic", D);
    for (int k = 0; k < D; ++k) box.periodic[k] = per[std::size_t(k)];
  }
  if (b->has("lo")) box.lo = Eigen::Map<const Vec<D>>(b->numbers("lo", D).data());
  if (b->has("hi")) box.hi = Eigen::Map<const Vec<D>>(b->numbers("hi", D).data());
  for (int k = 0; k < D; ++k) {
    if (!(box.hi[k] > box.lo[k])) b->fail("hi", fmt::format("expected hi > lo on every axis, but axis {} has lo = {}, hi = {}", k, box.lo[k], box.hi[k]));
  }
  b->finish();
}

// [[initial]] tables, applied in order:
//   type = "sine_wave": the paper's Sec. III initial condition, delta = amplitude
//     sin(2 pi (i - 1) / wavelength) for particle i = 1..N (by id), added to the positions
//     (field = "displacement") or set as the velocities (field = "velocity") along `axis`;
//   type = "velocity": the velocity `value` (a D-vector) for the particles of `groups`; with
//     `wavevector` k (a D-vector), a wave: value sin(k . x); with `sum = true` added to the
//     velocities as they stand (LAMMPS's `velocity ... sum yes`), so that waves superpose (the
//     Taylor-Green vortex is two);
//   type = "displacement": `value` (a D-vector) added to the positions of `groups`;
//   type = "maxwell": Maxwell-Boltzmann velocities at kT = `temperature` for `groups`, from the
//     random `seed`; with `temperature_last`, kT varies linearly with the particle id from
//     `temperature` (first) to `temperature_last` (last); `zero_momentum` removes the group's net
//     momentum, `exact` scales the velocities to sum m v^2 = D n kT; `distribution` "gaussian"
//     (the default) or "uniform" (each component uniform with the same variance, as LAMMPS's
//     `velocity create` draws them: a like-for-like start for the benchmarks);
//   type = "global": a thermostat or other system variable `name` set to `value`;
//   type = "field": the per-particle variable `name` (a SPAM energy) set for `groups` to
//     value + gradient . x + amplitude prod_a cos(wavenumber_a x_a): `value` alone for a uniform
//     field; `gradient` (a D-vector) for a linear one; `amplitude` with `wavenumber` (a
//     D-vector, 0 where the mode is flat) for a cosine perturbation; with `sum = true` added to
//     the field as it stands (`value` then 0 unless given).
template <int D>
void apply_initial(const ConfigTable& t, const Scene<D>& scene, State<D>& y) {
  const std::string type = t.choice("type", {"sine_wave", "velocity", "displacement", "maxwell", "global", "field"});
  const Particles& particles = scene.particles;
  if (type == "sine_wave") {
    const bool displacement = t.choice("field", {"displacement", "velocity"}) == "displacement";
    const double amplitude = t.number("amplitude");
    const double wavelength = t.number("wavelength", Range::positive());
    const auto axis = Eigen::Index(t.integer_or("axis", 0, Range::between(0, D - 1)));
    auto target = displacement ? y.x() : y.v();
    for (std::size_t i = 0; i < particles.size(); ++i) {
      const double s = amplitude * std::sin(2.0 * std::numbers::pi * double(particles.id[i]) / wavelength);
      if (displacement) {
        target(axis, Eigen::Index(i)) += s;
      } else {
        target(axis, Eigen::Index(i)) = s;
      }
    }
  } else if (type == "velocity" || type == "displacement") {
    const GroupSelector g = t.has("groups") ? select_groups(t, scene) : GroupSelector{};
    const Vec<D> value = Eigen::Map<const Vec<D>>(t.numbers("value", D).data());
    const bool wave = type == "velocity" && t.has("wavevector");
    const Vec<D> k = wave ? Vec<D>(Eigen::Map<const Vec<D>>(t.numbers("wavevector", D).data())) : Vec<D>::Zero();
    const bool sum = type == "velocity" && t.boolean_or("sum", false);
    for (std::size_t i = 0; i < particles.size(); ++i) {
      if (!g(particles.group[i])) continue;
      if (type == "velocity") {
        const Vec<D> u = wave ? Vec<D>(value * std::sin(k.dot(y.x().col(Eigen::Index(i))))) : value;
        y.v().col(Eigen::Index(i)) = sum ? Vec<D>(y.v().col(Eigen::Index(i)) + u) : u;
      } else {
        y.x().col(Eigen::Index(i)) += value;
      }
    }
  } else if (type == "maxwell") {
    const GroupSelector g = t.has("groups") ? select_groups(t, scene) : GroupSelector{};
    const double kt0 = t.number("temperature", Range::non_negative());
    const double kt1 = t.number_or("temperature_last", kt0, Range::non_negative());
    std::mt19937_64 rng(std::uint64_t(t.integer_or("seed", 1, Range::at_least(0))));
    std::normal_distribution<double> gauss;
    // Or uniform on [-sqrt 3, sqrt 3] (unit variance too): LAMMPS's `velocity create` default.
    const bool uniform = t.choice_or("distribution", "gaussian", {"gaussian", "uniform"}) == "uniform";
    std::uniform_real_distribution<double> flat(-std::sqrt(3.0), std::sqrt(3.0));
    const double last = std::max(1.0, double(particles.size() - 1));
    for (std::size_t i = 0; i < particles.size(); ++i) {
      const double kt = kt0 + (kt1 - kt0) * double(particles.id[i]) / last;
      for (int a = 0; a < D; ++a) {
        // Drawn for every particle: the same stream whatever the groups.
        const double v = std::sqrt(kt / scene.mass_of(i)) * (uniform ? flat(rng) : gauss(rng));
        if (g(particles.group[i])) y.v()(a, Eigen::Index(i)) = v;
      }
    }
    // Optionally, as LAMMPS's `velocity create` does: the group's net momentum removed, and the
    // velocities scaled so that sum m v^2 = D n kT exactly (a uniform temperature only).
    const bool zero = t.boolean_or("zero_momentum", false), exact = t.boolean_or("exact", false);
    if (exact && kt1 != kt0) t.fail("exact", "an exact temperature needs a uniform one (no temperature_last)");
    std::vector<Eigen::Index> members;
    for (std::size_t i = 0; i < particles.size(); ++i)
      if (g(particles.group[i])) members.push_back(Eigen::Index(i));
    if (zero && !members.empty()) {
      Vec<D> mean = Vec<D>::Zero();
      for (const Eigen::Index i : members) mean += y.v().col(i);
      mean /= double(members.size());
      for (const Eigen::Index i : members) y.v().col(i) -= mean;
    }
    if (exact && !members.empty()) {
      double sum = 0.0;
      for (const Eigen::Index i : members) sum += scene.mass_of(std::size_t(i)) * y.v().col(i).squaredNorm();
      const double scale = sum > 0.0 ? std::sqrt(D * double(members.size()) * kt0 / sum) : 0.0;
      for (const Eigen::Index i : members) y.v().col(i) *= scale;
    }
  } else {
    const bool global = type == "global";
    const std::string name = t.string("name");
    const auto& names = global ? y.layout().globals : y.layout().fields;
    if (std::find(names.begin(), names.end(), name) == names.end()) {
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      t.fail("name", fmt::format("no {} variable named \"{}\"; the terms of this case carry {}", global ? "system" : "per-particle", name,
                                 list.empty() ? "none" : list));
    }
    const bool sum = !global && t.boolean_or("sum", false);
    const double value = sum ? t.number_or("value", 0.0) : t.number("value");
    if (global) {
      y.globals()[y.global_index(name)] = value;
    } else {
      const GroupSelector g = t.has("groups") ? select_groups(t, scene) : GroupSelector{};
      const Vec<D> gradient = t.has("gradient") ? Vec<D>(Eigen::Map<const Vec<D>>(t.numbers("gradient", D).data())) : Vec<D>::Zero();
      const double amplitude = t.number_or("amplitude", 0.0);
      const Vec<D> k = amplitude != 0.0 ? Vec<D>(Eigen::Map<const Vec<D>>(t.numbers("wavenumber", D).data())) : Vec<D>::Zero();
      auto f = y.field(y.field_index(name));
      for (std::size_t i = 0; i < particles.size(); ++i) {
        if (!g(particles.group[i])) continue;
        const Vec<D> x = y.x().col(Eigen::Index(i));
        f[i] = (sum ? f[i] : 0.0) + value + gradient.dot(x) + amplitude * (k.array() * x.array()).cos().prod();
      }
    }
  }
  t.finish();
}

// The optional `stages` key of a term, operation or diagnostic: names of existing stages.
std::vector<std::string> read_stage_list(const ConfigTable& t, const std::set<std::string>& stages) {
  if (!t.has("stages")) return {};
  std::vector<std::string> names = t.strings("stages");
  for (const auto& n : names) {
    if (!stages.contains(n)) {
      std::string list;
      for (const auto& s : stages) list += (list.empty() ? "" : ", ") + s;
      t.fail("stages", fmt::format("no stage named \"{}\"; the stages are {}", n, list));
    }
  }
  return names;
}

}  // namespace

template <int D>
Simulation<D> build_simulation(const ConfigTable& root) {
  read_case_info(root);
  double mass = 1.0;
  std::vector<FileField> file_fields;
  Arrangement<D> arrangement = read_particles<D>(root, mass, file_fields);
  Box<D> box = arrangement.box;
  read_box<D>(root.optional_table("box"), box);

  std::optional<double> skin;  // none: a fraction of the largest cutoff (System::kSkinFraction)
  if (const auto nb = root.optional_table("neighbour")) {
    if (nb->has("skin")) skin = nb->number("skin", Range::non_negative());
    nb->finish();
  }

  // Stage names first: terms, operations and diagnostics may name the stages they act in.
  const std::vector<ConfigTable> stage_tables = root.tables("stages");
  std::set<std::string> stage_names;
  for (const ConfigTable& s : stage_tables) {
    const std::string name = s.string("name");
    if (!stage_names.insert(name).second) s.fail("name", fmt::format("expected a unique stage name, but \"{}\" is used twice", name));
  }

  Simulation<D> sim(System<D>(box, arrangement.particles, mass, skin));
  const Scene<D> scene{sim.system.particles(), sim.system.box(), arrangement.x, arrangement.bonds, mass};

  TermRegistry<D> terms;
  md::register_terms<D>(terms);
  boundaries::register_terms<D>(terms);
  sph::register_terms<D>(terms);
  std::vector<ConfigTable> term_tables;
  if (root.has("terms")) term_tables = root.tables("terms");
  const bool unequal = !scene.particles.mass.empty();  // the sets' masses differ
  for (const ConfigTable& t : term_tables) {
    std::vector<std::string> stages = read_stage_list(t, stage_names);
    auto term = terms.make(t, scene);
    if (unequal && !term->traits().unequal_masses)
      t.fail("type", fmt::format("the {} term assumes one particle mass, but the particle sets' masses differ; give every set the same mass",
                                 term->name()));
    sim.system.add(std::move(term), std::move(stages));
  }
  if (const auto* nl = sim.system.neighbours()) {
    try {
      nl->check_box(box);
    } catch (const std::invalid_argument& e) {
      root.table("box").fail("hi", e.what());
    }
  }

  OperationRegistry<D> operations;
  md::register_operations<D>(operations);
  boundaries::register_operations<D>(operations);
  sph::register_operations<D>(operations, sim.system);
  if (root.has("operations")) {
    for (const ConfigTable& t : root.tables("operations")) {
      std::vector<std::string> stages = read_stage_list(t, stage_names);
      sim.operations.push_back({operations.make(t, scene), std::move(stages)});
    }
  }

  // The state: positions from the lattice, initial conditions, then the terms' own conditions.
  StateLayout layout;
  try {
    layout = sim.system.layout();
  } catch (const std::invalid_argument& e) {
    term_tables.back().fail("name", e.what());
  }
  sim.state = State<D>(arrangement.particles.size(), layout);
  sim.state.x() = arrangement.x;
  if (arrangement.v.cols() > 0) sim.state.v() = arrangement.v;
  sim.system.bind(sim.state);
  // The fields the initial conditions set, which the terms' prepare() then leaves alone. A
  // continuity density given so must be given for every particle (it has no other start) and
  // not also by a start_density: the field starts as NaN to find the particles it missed.
  std::vector<std::string> given;
  const auto& fields = layout.fields;
  const bool density_field = std::find(fields.begin(), fields.end(), "density") != fields.end();
  if (density_field) std::ranges::fill(sim.state.field(sim.state.field_index("density")), std::numeric_limits<double>::quiet_NaN());
  // The last to give the continuity density (a particle file's set, or an [[initial]] field),
  // and its key, for messages.
  std::optional<std::pair<ConfigTable, std::string>> density_given;
  const auto no_start_density = [&](const ConfigTable& t, std::string_view key, std::string_view by) {
    for (const ConfigTable& term : term_tables)
      if (term.has("start_density"))
        t.fail(key, fmt::format("the start density is given twice: by {} and by the spam term's start_density; keep one", by));
  };
  // Particle files' variables first, so that [[initial]] conditions can change them.
  for (const FileField& f : file_fields) {
    if (std::find(fields.begin(), fields.end(), f.name) == fields.end()) {
      if (f.strict)
        f.table.fail("file", fmt::format("column \"{}\" names no per-particle variable of this case's terms (they carry {}); the columns spam reads "
                                        "besides are x, y, z, vx, vy, vz, mass, group and id",
                                        f.name, fields.empty() ? std::string("none") : fmt::format("{}", fmt::join(fields, ", "))));
      continue;
    }
    std::ranges::copy(f.values, sim.state.field(sim.state.field_index(f.name)).begin() + long(f.begin));
    if (std::find(given.begin(), given.end(), f.name) == given.end()) given.push_back(f.name);
    if (f.name == "density") {
      no_start_density(f.table, "file", "this set's file");
      density_given = {f.table, "file"};
    }
  }
  std::vector<ConfigTable> initial_tables;
  if (root.has("initial")) initial_tables = root.tables("initial");
  for (const ConfigTable& t : initial_tables) {
    apply_initial<D>(t, scene, sim.state);
    if (t.string("type") != "field" || !density_field || t.string("name") != "density") continue;
    no_start_density(t, "name", "this [[initial]] field");
    density_given = {t, "name"};
  }
  if (density_given) {
    if (std::find(given.begin(), given.end(), "density") == given.end()) given.push_back("density");
    const auto& [where, key] = *density_given;
    const auto rho = sim.state.field(sim.state.field_index("density"));
    const auto missed = std::count_if(rho.begin(), rho.end(), [](double r) { return std::isnan(r); });
    if (missed > 0)
      where.fail(key, fmt::format("{} of {} particles were given no initial density: a continuity density given by a file or an [[initial]] field "
                                  "must cover every particle",
                                  missed, rho.size()));
    if (std::any_of(rho.begin(), rho.end(), [](double r) { return !(r > 0.0); }))
      where.fail(key == "name" ? "value" : key, "expected an initial density above zero at every particle");
  }
  for (const Term<D>* t : sim.system.terms()) t->initialise(sim.system.particles(), sim.state);
  sim.system.prepare(sim.state, given);

  const ConfigTable it = root.table("integrator");
  const double dt = it.number("dt", Range::positive());
  // An adaptive step (run.hpp's AdaptiveStep): dt is then every stage's longest step.
  const std::optional<ConfigTable> adaptive = it.optional_table("adaptive");
  if (adaptive) {
    AdaptiveStep a;
    a.courant = adaptive->number_or("courant", a.courant, Range::positive());
    a.force = adaptive->number_or("force", a.force, Range::positive());
    a.diffusion = adaptive->number_or("diffusion", a.diffusion, Range::positive());
    a.min_dt = adaptive->number_or("min_dt", 1e-6 * dt, Range::positive());
    adaptive->finish();
    sim.adaptive = a;
  }
  const IntegratorRegistry<D> integrators = integrator_registry<D>();
  sim.integrator = integrators.make(it);
  try {
    sim.integrator->check(sim.system);
  } catch (const std::invalid_argument& e) {
    it.fail("type", e.what());
  }

  if (root.has("diagnostics")) {
    DiagnosticRegistry<D> diagnostics;
    md::register_diagnostics<D>(diagnostics, sim.system);
    boundaries::register_diagnostics<D>(diagnostics);
    sph::register_diagnostics<D>(diagnostics, sim.system, sim.state);
    // The Poincare section zeta = 0 of a thermostat variable (first particle's x and v).
    diagnostics.add("poincare", [&](const ConfigTable& t, const Scene<D>&) -> std::unique_ptr<Diagnostic<D>> {
      const std::string var = t.string("variable");
      if (!std::count(layout.globals.begin(), layout.globals.end(), var)) t.fail("variable", fmt::format("no system variable named \"{}\"", var));
      return std::make_unique<PoincareSection<D>>(var, t.string_or("file", "poincare.csv"));
    });
    // The largest Lyapunov exponent, with a companion integrated by the case's own method.
    diagnostics.add("lyapunov", [&](const ConfigTable& t, const Scene<D>&) -> std::unique_ptr<Diagnostic<D>> {
      if (!sim.operations.empty()) t.fail("type", "the Lyapunov exponent needs a scene without step operations");
      return std::make_unique<LyapunovExponent<D>>(integrators.make(it), t.number_or("separation", 1e-8, Range::positive()),
                                                   t.number_or("transient", 0.0, Range::non_negative()));
    });
    for (const ConfigTable& t : root.tables("diagnostics")) sim.diagnostics.push_back(diagnostics.make(t, scene));
    // Each thermo column once: thermo.csv's readers find a column by its name.
    std::vector<std::string> seen{"time", "kinetic_energy", "potential_energy", "total_energy", "conserved_energy"};
    for (std::size_t k = 0; k < sim.diagnostics.size(); ++k) {
      for (const std::string& c : sim.diagnostics[k]->columns()) {
        if (std::find(seen.begin(), seen.end(), c) != seen.end()) {
          root.tables("diagnostics")[k].fail("type", fmt::format("its thermo column \"{}\" is already another column's; thermo.csv needs each name "
                                                                 "once (front: set column; temperature: its groups name it)", c));
        }
        seen.push_back(c);
      }
    }
  }

  if (const auto l = root.optional_table("limits")) {
    sim.limits.energy_growth = l->number_or("energy_growth", 0.0, Range::non_negative());
    sim.limits.max_omega_dt = l->number_or("max_omega_dt", sim.limits.max_omega_dt, Range::positive());
    sim.limits.max_courant = l->number_or("max_courant", sim.limits.max_courant, Range::positive());
    l->finish();
  }

  if (adaptive) {
    const std::string_view method = sim.integrator->name();
    if (method != "leapfrog" && method != "rk4")
      it.fail("adaptive", fmt::format("an adaptive step needs a one-step method, leapfrog or rk4; {}", method == "gear"
                                          ? "gear's history (its Nordsieck vector) is scaled by one step length"
                                          : "verlet looks ahead to the neighbour list's next rebuild by the length of the step just taken"));
    if (!(sim.system.step_limits().range > 0.0))
      it.fail("adaptive", "an adaptive step is set by a continuum (spam) term's kernel range, sound speed and diffusion, and the model has none");
    if (sim.adaptive->courant > sim.limits.max_courant)
      adaptive->fail("courant", fmt::format("expected at most limits.max_courant = {}, the Courant number at which the run stops", sim.limits.max_courant));
    if (!(sim.adaptive->min_dt < dt)) adaptive->fail("min_dt", fmt::format("expected below integrator.dt = {}, the longest step", dt));
    for (std::size_t k = 0; k < sim.diagnostics.size(); ++k)
      if (sim.diagnostics[k]->even_steps())
        root.tables("diagnostics")[k].fail("type", fmt::format("{} samples every so many steps, which is a time average only where the steps are equal; "
                                                               "it cannot follow an adaptive step (integrator.adaptive)",
                                                               sim.diagnostics[k]->name()));
    for (std::size_t k = 0; k < sim.operations.size(); ++k)
      if (sim.operations[k].op->even_steps())
        root.tables("operations")[k].fail("type", fmt::format("{} takes the stage's dt as every step's, and cannot follow an adaptive step (integrator.adaptive)",
                                                              sim.operations[k].op->name()));
    sim.system.track_step_limits();
  }

  if (const auto c = root.optional_table("checkpoint")) {
    if (c->has("interval_steps")) sim.checkpoint_every = std::uint64_t(c->integer("interval_steps", Range::at_least(1)));
    sim.checkpoint_seconds = 60.0 * c->number_or("wall_minutes", sim.checkpoint_seconds / 60.0, Range::non_negative());
    c->finish();
  }

  if (const auto f = root.optional_table("fields")) {
    typename Simulation<D>::FieldOutput out;
    const std::vector<double> c = f->numbers("cells", D, Range::between(1, 1e5));
    for (int a = 0; a < D; ++a) {
      if (c[std::size_t(a)] != std::floor(c[std::size_t(a)])) f->fail("cells", "expected whole numbers of cells");
      out.cells[std::size_t(a)] = std::size_t(c[std::size_t(a)]);
    }
    out.h = f->number("h", Range::positive());
    if (f->has("lo") || f->has("hi")) {
      const Vec<D> lo = Eigen::Map<const Vec<D>>(f->numbers("lo", D).data()), hi = Eigen::Map<const Vec<D>>(f->numbers("hi", D).data());
      for (int a = 0; a < D; ++a)
        if (!(hi[a] > lo[a])) f->fail("hi", fmt::format("expected hi > lo on every axis, but axis {} has lo = {}, hi = {}", a, lo[a], hi[a]));
      out.extent = std::array<Vec<D>, 2>{lo, hi};
    }
    for (int a = 0; a < D; ++a)
      if (sim.system.box().periodic[a] && !(2.0 * out.h < sim.system.box().length()[a]))
        f->fail("h", fmt::format("expected a range under half the periodic box's length {} on axis {}", sim.system.box().length()[a], a));
    out.stress = f->boolean_or("stress", false);
    if (out.stress) {
      if (const std::string t = sim.system.term_without_virial(); !t.empty())
        f->fail("stress", "the pressure field needs the virial of every interparticle force, and term " + t + " has none in this model");
    }
    out.every = std::uint64_t(f->integer_or("every", 0, Range::at_least(0)));
    if (out.every > 0 && sim.adaptive)
      f->fail("every", "a sample every so many steps is a time average only where the steps are equal; it cannot follow an adaptive step (integrator.adaptive)");
    f->finish();
    sim.fields = out;
    // The time average between frames: a diagnostic, so that its sums go into checkpoints.
    if (out.every > 0)
      sim.diagnostics.push_back(std::make_unique<sph::FieldAverage<D>>(
          sph::LocalFields<D>(sph::field_grid<D>(out, sim.system.box()), out.h, out.stress), out.every));
  }

  // Rezoning makes the masses unequal, as do particle sets of different masses: what assumes
  // one mass cannot follow it.
  const bool rezoned = std::any_of(sim.operations.begin(), sim.operations.end(), [](const auto& o) { return o.op->name() == "rezone"; });
  if (rezoned || unequal) {
    const std::string why = rezoned ? "a rezone operation splits and merges particles" : "the particle sets' masses differ";
    for (std::size_t k = 0; k < sim.diagnostics.size(); ++k) {
      const std::string_view n = sim.diagnostics[k]->name();
      if (n == "chain_profile" || n == "expansion_entropy" || n == "lyapunov")
        root.tables("diagnostics")[k].fail("type", fmt::format("{} assumes equal masses, and {}", n, why));
    }
  }

  if (root.has("output")) {
    const ConfigTable t = root.table("output");
    sim.output.frames = t.boolean_or("frames", true);
    if (t.has("formats")) {
      const std::vector<std::string> f = t.strings("formats");
      for (const std::string& name : f)
        if (name != "vtk" && name != "xyz") t.fail("formats", fmt::format("expected \"vtk\" or \"xyz\", got \"{}\"", name));
      sim.output.vtk = std::find(f.begin(), f.end(), "vtk") != f.end();
      sim.output.xyz = std::find(f.begin(), f.end(), "xyz") != f.end();
    }
    if (t.has("arrays")) {
      sim.output.arrays = t.strings("arrays");
      sim.output.arrays_key = t.where_key("arrays");
    }
    sim.output.lammps_data = t.boolean_or("lammps_data", false);
    if (sim.output.lammps_data) {
      if (rezoned) t.fail("lammps_data", "a rezone operation gives particles masses of their own, and an atomic LAMMPS data file has one mass a type");
      const Particles& p = sim.system.particles();
      if (!p.mass.empty()) {
        std::vector<double> first(p.group_names.size(), -1.0);
        for (std::size_t i = 0; i < p.mass.size(); ++i) {
          double& m = first[std::size_t(p.group[i])];
          if (m < 0.0) m = p.mass[i];
          if (m != p.mass[i])
            t.fail("lammps_data", fmt::format("group {} holds particles of different masses, and an atomic LAMMPS data file has one mass a type (a group)",
                                              p.group_names[std::size_t(p.group[i])]));
        }
      }
    }
    t.finish();
  }

  for (const ConfigTable& s : stage_tables) {
    Stage st;
    st.name = s.string("name");
    st.dt = s.number_or("dt", dt, Range::positive());
    st.duration = s.number("duration", Range::positive());
    st.thermo_interval = s.number("thermo_interval", Range::positive());
    st.frame_interval = s.number_or("frame_interval", 0.0, Range::positive());
    if (!sim.adaptive || s.has("minimize")) {  // whole numbers of steps (a minimiser's are its iterations)
      st.steps = whole_steps(s, "duration", st.duration, st.dt);
      st.thermo_every = whole_steps(s, "thermo_interval", st.thermo_interval, st.dt);
      st.frame_every = s.has("frame_interval") ? whole_steps(s, "frame_interval", st.frame_interval, st.dt) : 0;
    } else if (sim.adaptive && !(sim.adaptive->min_dt < st.dt)) {
      s.fail("dt", fmt::format("expected above integrator.adaptive.min_dt = {}: the stage's dt is its longest step", sim.adaptive->min_dt));
    }
    if (s.has("periodic")) st.periodic = s.booleans("periodic", D);
    if (s.has("minimize")) {  // FIRE in this stage (core/fire.hpp), as LAMMPS's min_style fire
      const ConfigTable m = s.table("minimize");
      FireSettings f;
      f.ftol = m.number_or("ftol", f.ftol, Range::positive());
      f.etol = m.number_or("etol", f.etol, Range::non_negative());
      f.dt_max = m.number_or("dt_max", f.dt_max, Range::at_least(1.0));
      f.dmax = m.number_or("dmax", f.dmax, Range::positive());
      m.finish();
      if (const Term<D>* t = Fire<D>::unfit(sim.system.terms_in(st.name)))
        s.fail("minimize", fmt::format("minimisation needs forces from a potential energy alone, but term {} depends on velocities, "
                                       "changes dx/dt or carries variables of its own; limit it to the other stages (its `stages` key)",
                                       t->name()));
      for (const auto& o : sim.operations)
        if (o.runs_in(st.name))
          s.fail("minimize", fmt::format("step operation {} would act between the minimiser's iterations; limit it to the other stages (its `stages` key)",
                                         o.op->name()));
      sim.stage_methods[sim.stages.size()] = std::make_unique<Fire<D>>(f);
    }
    s.finish();
    sim.stages.push_back(std::move(st));
  }
  root.finish();
  return sim;
}

}  // namespace spam::app
