#pragma once
// A run is a sequence of stages (e.g. "equilibrate" then "collapse"). Each stage integrates for a
// whole number of steps, applies the step operations after every step, and reports thermo rows
// and frames to an observer at fixed step intervals. With an adaptive step (AdaptiveStep) a
// stage runs for its duration instead, in steps set by the flow, each cut to land on the next
// thermo row, frame or the stage's end.
#include <algorithm>
#include <array>
#include <chrono>
#include <optional>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <map>
#include <memory>
#include <numeric>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "spam/core/diagnostic.hpp"
#include "spam/core/integrator.hpp"
#include "spam/core/parallel.hpp"
#include "spam/core/simd.hpp"
#include "spam/core/step_operation.hpp"

namespace spam {

struct Stage {
  std::string name;
  double dt = 0.0;
  std::uint64_t steps = 0;
  std::uint64_t thermo_every = 1;  ///< steps between thermo rows
  std::uint64_t frame_every = 0;   ///< steps between frames; 0: first and last only
  std::vector<bool> periodic;      ///< the box's periodicity in this stage; empty: unchanged
  /// The same in time, for an adaptive step (where dt is the longest step): the stage's length,
  /// the time between thermo rows and between frames (0: first and last only).
  double duration = 0.0, thermo_interval = 0.0, frame_interval = 0.0;
};

/// An adaptive time step (the case's [integrator.adaptive]), set before every step from the
/// continuum terms' last evaluation (Term::step_limits) as the least of
///   the stage's dt (the longest step),
///   courant / max_i ((c_i + |v_i|) / h)          the CFL condition,
///   force sqrt(h / max_i |dv_i/dt|)              the force condition,
///   diffusion h^2 / max_i (nu_i, D_T,i)          the viscous and thermal diffusion condition,
/// with h the kernel range (Monaghan, Annu. Rev. Astron. Astrophys. 30, 543 (1992); Morris, Fox
/// & Zhu, J. Comput. Phys. 136, 214 (1997), Eqs. 22-24, whose 0.25 h/c, 0.25 sqrt(h/f) and
/// 0.125 h^2/nu are for the smoothing length h = range / 2 of their spline; the defaults are
/// theirs over the range). A step below min_dt stops the run.
struct AdaptiveStep {
  double courant = 0.125;
  double force = 0.25 / 1.4142135623730951;
  double diffusion = 0.125 / 4.0;
  double min_dt = 0.0;
};

/// One thermo row. Energies in the paper's reduced units (m = kappa = d = 1, or epsilon = 1).
struct ThermoRow {
  std::uint64_t step = 0;
  double time = 0.0;
  double kinetic = 0.0;
  double potential = 0.0;
  std::vector<double> extra;  ///< the values of Simulation::thermo_columns()
  double total() const { return kinetic + potential; }
};

/// Where a run stands between two steps: enough, beside the simulation's own state, to go on
/// from there exactly as if it had never stopped (a checkpoint holds one).
struct ResumePoint {
  std::size_t stage = 0;        ///< index of the current stage
  std::uint64_t done = 0;       ///< steps of that stage already taken
  double stage_start = 0.0;     ///< time at which that stage began
  double start_total = 0.0;     ///< the first thermo row's total energy (for limits.energy_growth)
  double start_kinetic = 0.0;   ///< and its kinetic energy
};

template <int D>
struct Simulation;

template <int D>
class Observer {
 public:
  virtual ~Observer() = default;
  /// Once, before the first row: the names of ThermoRow::extra.
  virtual void columns(const std::vector<std::string>&) {}
  virtual void thermo(const ThermoRow&) {}
  virtual void frame(System<D>&, const State<D>&, std::uint64_t /*step*/, double /*time*/) {}
  /// Called about twice a second: fraction of all steps done, steps per second so far.
  virtual void progress(double /*fraction*/, double /*steps_per_second*/) {}
  /// Asked after every step: true stops the run cleanly (a signal asked it to).
  virtual bool interrupted() const { return false; }
  /// Asked to write a checkpoint: every Simulation::checkpoint_every steps, before stopping on a
  /// signal, and at the end of the run.
  virtual void checkpoint(const Simulation<D>&, const ResumePoint&) {}
};

/// Why a run stopped early: the reason, the step, the particle (its id, -1 if none) and a hint.
struct Stop {
  std::string reason;
  std::uint64_t step = 0;
  std::int64_t particle = -1;
  std::string hint;
};

struct RunResult {
  std::string exit = "completed";  ///< "completed" or the reason the run stopped
  std::optional<Stop> stop;
  std::uint64_t steps = 0;
  double wall_seconds = 0.0;    ///< all of run()
  double start_seconds = 0.0;   ///< of which before the first step: first neighbour build, first frame, ...
  double output_seconds = 0.0;  ///< and in the observer after that: frames, thermo rows, checkpoints
  /// The stepping alone (as LAMMPS's "Loop time", less its output): the figure for benchmarks.
  double loop_seconds() const { return wall_seconds - start_seconds - output_seconds; }
};

/// The limits a run is held to (the case's [limits] table).
struct Limits {
  double energy_growth = 0.0;  ///< stop when |E - E0| exceeds this times max(|E0|, K0); 0: off
  double max_omega_dt = 2.0;   ///< stop when omega_max dt exceeds this (2 is Verlet's bound)
  /// Stop when the Courant number dt max_i (c_i + |v_i|) / h exceeds this (SPAM's CFL condition).
  /// The fastest SPAM mode has omega ~ c pi / a for particle spacing a ~ h / 3 (Lucy's kernel at
  /// the usual resolution), and omega dt < 2 is Verlet's bound: dt < 0.2 h / c.
  double max_courant = 0.25;
};

template <int D>
struct Simulation {
  /// A step operation and the stages it runs in (every stage if empty).
  struct Operation {
    std::unique_ptr<StepOperation<D>> op;
    std::vector<std::string> stages;
    bool runs_in(const std::string& stage) const {
      return stages.empty() || std::find(stages.begin(), stages.end(), stage) != stages.end();
    }
  };

  explicit Simulation(System<D> s, std::unique_ptr<Integrator<D>> method = {})
      : system(std::move(s)), integrator(std::move(method)) {}

  System<D> system;
  State<D> state;
  std::unique_ptr<Integrator<D>> integrator;
  /// A stage's own method, by stage index (a minimize stage's FIRE); the integrator elsewhere.
  std::map<std::size_t, std::unique_ptr<Integrator<D>>> stage_methods;
  Integrator<D>& method(std::size_t stage) {
    const auto it = stage_methods.find(stage);
    return it == stage_methods.end() ? *integrator : *it->second;
  }
  std::vector<Operation> operations;
  std::vector<Stage> stages;
  std::vector<std::unique_ptr<Diagnostic<D>>> diagnostics;
  /// Grid fields to write with every frame (Eq. 22 interpolation), if the case asks for them.
  struct FieldOutput {
    std::array<std::size_t, D> cells{};
    double h = 0.0;
    std::optional<std::array<Vec<D>, 2>> extent;  ///< the grid's own [lo, hi], else the box's
    bool stress = false;      ///< the pressure tensor too (the model's virial)
    std::uint64_t every = 0;  ///< steps between the samples averaged into each frame; 0: the frame's state alone
  };
  std::optional<FieldOutput> fields;
  /// What the app writes of the particles (the case's [output] table).
  struct OutputChoices {
    bool frames = true;                               ///< particle frames at all
    bool vtk = true, xyz = false;                     ///< their formats: .vtp with particles.pvd, extended XYZ
    std::optional<std::vector<std::string>> arrays;  ///< the frames' per-particle arrays; all if absent
    std::string arrays_key;                           ///< "file:line: output.arrays", for the check at the first frame
    bool lammps_data = false;                         ///< OUT/final.data, the last state as LAMMPS's write_data
  };
  OutputChoices output;
  Limits limits;
  std::uint64_t checkpoint_every = 0;  ///< steps between checkpoints (over the whole run); 0: none
  /// Wall-clock seconds between checkpoints, beside the step interval (15 minutes unless the case
  /// or --checkpoint-minutes says otherwise); 0: none. A run killed outright loses at most this.
  double checkpoint_seconds = 900.0;
  /// Under a decomposition: cuts the whole simulation (System::gather_whole) into the ranks'
  /// parts anew, as a restart on any number of ranks does. A checkpoint gathers the ranks'
  /// particles, is written in the one-process format and then calls this, so that the run goes
  /// on exactly as a run restarted from it. Empty in one process.
  std::function<void(Simulation&)> redecompose;
  double time = 0.0;
  std::uint64_t step = 0;
  std::optional<AdaptiveStep> adaptive;  ///< steps set by the flow; none: every stage's dt
  double next_dt = 0.0;                  ///< with `adaptive`: the step the flow allows next (checkpointed)

  /// Names of the thermo columns beyond the energies: conserved_energy (with a thermostat that
  /// keeps a reservoir), then every diagnostic's columns.
  std::vector<std::string> thermo_columns() const {
    std::vector<std::string> c;
    if (system.has_reservoir()) c.push_back("conserved_energy");
    if (adaptive) c.push_back("dt");
    for (const auto& d : diagnostics)
      for (auto& n : d->columns()) c.push_back(std::move(n));
    return c;
  }

  /// What travels with the particles under a decomposition besides the state: the methods'
  /// per-particle history (Integrator::history: the integrator's, then each minimize stage's,
  /// the resting ones too, so that a checkpoint holds each whole, as one process writes it), then
  /// the diagnostics' data (Diagnostic::companions).
  std::vector<State<D>*> carried() {
    std::vector<State<D>*> c = integrator->history(state);
    for (auto& [stage, m] : stage_methods)
      for (State<D>* h : m->history(state)) c.push_back(h);
    for (auto& d : diagnostics)
      for (State<D>* s : d->companions()) c.push_back(s);
    return c;
  }

  std::uint64_t total_steps() const {
    std::uint64_t n = 0;
    for (const auto& s : stages) n += s.steps;
    return n;
  }
  /// The fraction of the run done (by steps; by time with an adaptive step).
  double fraction_done() const {
    if (!adaptive) return double(step) / double(std::max<std::uint64_t>(total_steps(), 1));
    double total = 0.0;
    for (const auto& s : stages) total += s.duration;
    return total > 0.0 ? time / total : 1.0;
  }
};

template <int D>
ThermoRow measure(Simulation<D>& sim) {
  ThermoRow r{sim.step, sim.time, sim.system.kinetic_energy(sim.state), sim.system.potential_energy(sim.time, sim.state), {}};
  if (sim.system.has_reservoir()) r.extra.push_back(r.total() + sim.system.reservoir_energy(sim.time, sim.state));
  if (sim.adaptive) r.extra.push_back(sim.next_dt);
  for (auto& d : sim.diagnostics) d->values(sim.system, sim.state, sim.time, r.extra);
  return r;
}

namespace detail {
template <int D>
void permute_all(Simulation<D>& sim, std::span<const std::size_t> perm) {
  sim.integrator->permute(perm);
  for (auto& [stage, m] : sim.stage_methods) m->permute(perm);
  for (auto& d : sim.diagnostics) d->permute(perm);
}
// The index of the first particle with a non-finite position or velocity, or -1.
template <int D>
long first_non_finite(const State<D>& y) {
  const auto d = y.data();
  // One branch-free pass first: v - v is 0 for a finite v and NaN otherwise, and a sum with a
  // NaN in it is NaN. Eight independent sums keep the adders busy.
  const double probe = parallel_sum(d.size(), [&](std::size_t begin, std::size_t end) {
    return simd::fastest([&] {
      simd::Double4 part[2] = {};
      std::size_t m = begin;
      for (; m + 8 <= end; m += 8) {
        for (std::size_t l = 0; l < 2; ++l) {
          simd::Double4 q;
          std::memcpy(&q, d.data() + m + 4 * l, sizeof q);
          part[l] += q - q;
        }
      }
      double rest = 0.0;
      for (; m < end; ++m) rest += d[m] - d[m];
      return simd::sum(part[0] + part[1]) + rest;
    });
  });
  if (std::isfinite(probe)) return -1;
  for (std::size_t k = 0; k < 2 * D * y.particles(); ++k) {
    if (!std::isfinite(d[k])) return long((k % (D * y.particles())) / D);
  }
  return std::all_of(y.extras().begin(), y.extras().end(), [](double v) { return std::isfinite(v); }) ? -1 : 0;
}

// Largest angular frequency omega_max = sqrt(2 max_i grad_i^2 Phi / m_i): for pair forces the
// Hessian's off-diagonal blocks of a row sum to at most its diagonal (Gershgorin), so this bounds
// the highest normal-mode frequency (exact for the harmonic chain, omega_max = 2).
template <int D>
std::pair<double, long> fastest_mode(Simulation<D>& sim) {
  Columns<D> f;
  std::vector<double> lap;
  sim.system.configurational(sim.time, sim.state, f, lap);
  if (lap.empty()) return {0.0, -1};
  double worst = 0.0;  // max_i lap_i / m_i
  long at = -1;
  for (std::size_t i = 0; i < lap.size(); ++i)
    if (const double w = lap[i] / sim.system.mass(i); w > worst || at < 0) worst = w, at = long(i);
  if (sim.system.domain()) {  // over every rank; the particle only where this rank has it
    const double local = worst;
    worst = sim.system.max_over_ranks(worst);
    if (local < worst) at = -1;
  }
  return {std::sqrt(std::max(0.0, 2.0 * worst)), at};
}

// The CFL check: a stop if dt times the fastest signal rate of the continuum terms is above
// limits.max_courant.
template <int D>
std::optional<Stop> courant_stop(Simulation<D>& sim, double dt, std::pair<double, long> signal) {
  const auto [rate, who] = signal;
  if (rate * dt <= sim.limits.max_courant) return std::nullopt;
  return Stop{fmt::format("time step too large for the sound speed (CFL): dt (c + |v|) / h = {:.4g} > limits.max_courant = {:.4g}",
                          rate * dt, sim.limits.max_courant),
              // (an index from the step's last evaluation, before a rezoning may have renumbered)
              sim.step, who < 0 || std::size_t(who) >= sim.system.particles().size() ? std::int64_t(-1) : sim.system.particles().id[std::size_t(who)],
              fmt::format("use dt <= {:.4g}, or a longer kernel range h", sim.limits.max_courant / rate)};
}
template <int D>
std::optional<Stop> courant_stop(Simulation<D>& sim, double dt) {
  auto [rate, who] = sim.system.signal_rate(sim.time, sim.state);
  if (const double all = sim.system.max_over_ranks(rate); all > rate) rate = all, who = -1;  // over every rank
  return courant_stop(sim, dt, {rate, who});
}

// An adaptive run's next step (AdaptiveStep) from the terms' last evaluation, the least over the
// ranks; `evaluate` evaluates the rates at the state first (at a stage's start, where the last
// evaluation, if any, was of another state or stage).
template <int D>
double adaptive_step(Simulation<D>& sim, double longest, bool evaluate) {
  if (evaluate) {
    State<D> f = sim.state;
    sim.system.rates(sim.time, sim.state, f);
  }
  const AdaptiveStep& a = *sim.adaptive;
  const StepLimits l = sim.system.step_limits();
  double dt = longest;
  if (l.signal > 0.0) dt = std::min(dt, a.courant / l.signal);
  if (const double acc = sim.system.evaluated_acceleration(); acc > 0.0 && l.range > 0.0) dt = std::min(dt, a.force * std::sqrt(l.range / acc));
  if (l.diffusion > 0.0) dt = std::min(dt, a.diffusion / l.diffusion);
  return -sim.system.max_over_ranks(-dt);
}

// The next output time of an adaptive stage (begun at `start`): the next multiple of `interval`
// after t (within a billionth of an interval, t is on one already).
inline double next_output(double start, double interval, double t) {
  return start + interval * (std::floor((t - start) / interval + 1e-9) + 1.0);
}

// Enters a stage: its terms, and its periodicity of the box. Under a decomposition a change of
// periodicity is a new cut, as at a checkpoint: the whole simulation is gathered, its box
// changed, and cut anew (Simulation::redecompose), since the slabs and their images of a
// periodic axis do not hold for an open one.
template <int D>
void enter(Simulation<D>& sim, const Stage& stage) {
  std::optional<std::array<bool, D>> periodic;
  if (!stage.periodic.empty()) {
    periodic.emplace();
    for (int a = 0; a < D; ++a) (*periodic)[a] = stage.periodic[std::size_t(a)];
  }
  const bool recut = sim.redecompose && periodic && *periodic != sim.system.box().periodic;
  if (recut) sim.system.gather_whole(sim.state, sim.carried());
  sim.system.enter_stage(stage.name, periodic);
  if (recut) sim.redecompose(sim);
}
}  // namespace detail

/// Runs every stage to its end, or until a stop. With `resume` (from a checkpoint restored into
/// sim) it goes on from that point: the first thermo row and frame are not repeated, and the
/// stage in progress is not restarted.
template <int D>
RunResult run(Simulation<D>& sim, Observer<D>& observer, const std::optional<ResumePoint>& resume = std::nullopt) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  auto last_progress = t0, last_checkpoint = t0;
  RunResult result;
  const auto seconds = [&] { return std::chrono::duration<double>(clock::now() - t0).count(); };
  const auto output = [&](auto&& write) {  // an observer call in the step loop, timed
    const auto t1 = clock::now();
    write();
    result.output_seconds += std::chrono::duration<double>(clock::now() - t1).count();
  };
  // A checkpoint; under a decomposition of the whole simulation gathered (in the order of the
  // ids, the method's history with it), then cut anew (Simulation::redecompose).
  const auto checkpoint = [&](const ResumePoint& at) {
    if (!sim.redecompose) return observer.checkpoint(sim, at);
    sim.system.gather_whole(sim.state, sim.carried());
    observer.checkpoint(sim, at);
    sim.redecompose(sim);
  };

  sim.integrator->check(sim.system);
  observer.columns(sim.thermo_columns());
  ResumePoint at;
  if (resume) {
    at = *resume;
  } else {
    if (!sim.stages.empty()) detail::enter(sim, sim.stages.front());
    // (Under a domain the diagnostics' data migrates with the particles at every rebuild.)
    if (const auto perm = sim.system.begin_step(sim.state, sim.carried()); !perm.empty()) detail::permute_all(sim, perm);
    sim.system.take_migrated();  // no method has started yet
    if (sim.adaptive && !sim.stages.empty()) sim.next_dt = detail::adaptive_step(sim, sim.stages.front().dt, true);  // for the first row
    const ThermoRow start = measure(sim);  // once: diagnostics may keep the first row as their origin
    observer.thermo(start);
    observer.frame(sim.system, sim.state, sim.step, sim.time);
    at.start_total = start.total();
    at.start_kinetic = start.kinetic;
  }

  State<D> good = sim.state;  // the state before the current step (Integrator::advance)
  const double energy_scale = std::max(std::abs(at.start_total), at.start_kinetic);
  const auto id = [&](long index) { return index < 0 ? std::int64_t(-1) : sim.system.particles().id[std::size_t(index)]; };
  const auto stop = [&](Stop s, const State<D>* last_good) {
    // The last good state is written first (unless it is the frame just written, or a rezoning
    // since has changed the particle set it belongs to), then the reason.
    if (last_good && last_good->particles() == sim.system.particles().size()) observer.frame(sim.system, *last_good, sim.step, sim.time);
    result.stop = s;
    result.exit = s.reason + " at step " + std::to_string(s.step) + (s.particle >= 0 ? ", particle " + std::to_string(s.particle) : "");
    result.steps = sim.step;
    result.wall_seconds = seconds();
    return result;
  };

  for (std::size_t si = at.stage; si < sim.stages.size(); ++si) {
    const Stage& stage = sim.stages[si];
    Integrator<D>& method = sim.method(si);
    const bool resumed = resume && si == resume->stage;  // the stage in progress at the checkpoint
    // (A minimiser's stage keeps its own steps.)
    const bool adaptive = sim.adaptive && &method == sim.integrator.get();
    detail::enter(sim, stage);
    at.stage = si;
    if (!resumed) {
      at.done = 0;
      at.stage_start = sim.time;
      if (const auto perm = sim.system.begin_step(sim.state, sim.carried()); !perm.empty()) detail::permute_all(sim, perm);
      sim.system.take_migrated();  // the method starts below
      // (Not before a stage of its own method: a minimiser keeps itself stable, by its resets and
      // its cap on each iteration's displacement, from a start as overlapped as it comes.)
      if (const auto [omega, who] = &method == sim.integrator.get() ? detail::fastest_mode(sim) : std::pair<double, long>{0.0, -1};
          omega * stage.dt > sim.limits.max_omega_dt) {
        return stop({fmt::format("time step too large for the fastest vibration: omega_max dt = {:.4g} > limits.max_omega_dt = {:.4g} in stage {}",
                                 omega * stage.dt, sim.limits.max_omega_dt, stage.name),
                     sim.step, id(who), fmt::format("use dt <= {:.4g} (omega_max = {:.4g})", sim.limits.max_omega_dt / omega, omega)},
                    &sim.state);
      }
      if (adaptive) sim.next_dt = detail::adaptive_step(sim, stage.dt, true);
      const double first = adaptive ? sim.next_dt : stage.dt;
      if (auto s = detail::courant_stop(sim, first)) return stop(std::move(*s), &sim.state);
      method.start(sim.system, sim.state, sim.time, first);
      for (auto& d : sim.diagnostics) d->start(sim.system, sim.state, sim.time, first);
    }
    for (auto& o : sim.operations)
      if (o.runs_in(stage.name)) o.op->start(sim.time, stage.dt);  // (one that needs a fixed dt refuses an adaptive run)
    if (result.start_seconds == 0.0) result.start_seconds = seconds();
    const double stage_end = at.stage_start + stage.duration;
    for (std::uint64_t k = at.done + 1; adaptive ? sim.time < stage_end : k <= stage.steps; ++k) {
      // The step: the stage's, or the flow's, cut to land on the next output time (or halved
      // where a whole step would leave a sliver before it).
      double dt = stage.dt, target = 0.0, thermo_at = 0.0, frame_at = 0.0;
      bool lands = false;
      if (adaptive) {
        if (sim.next_dt < sim.adaptive->min_dt) {
          return stop({fmt::format("adaptive time step {:.4g} below integrator.adaptive.min_dt = {:.4g}", sim.next_dt, sim.adaptive->min_dt), sim.step, -1,
                       "the flow has become too fast or too stiff for the kernel range: look for squeezed particles at walls, or lower min_dt"},
                      &sim.state);
        }
        thermo_at = detail::next_output(at.stage_start, stage.thermo_interval, sim.time);
        frame_at = stage.frame_interval > 0.0 ? detail::next_output(at.stage_start, stage.frame_interval, sim.time) : stage_end;
        target = std::min({stage_end, thermo_at, frame_at});
        dt = sim.next_dt;
        if (const double left = target - sim.time; dt >= left) {
          dt = left, lands = true;
        } else if (2.0 * dt > left) {
          dt = 0.5 * left;
        }
      }
      // Under a domain, the method's history and the diagnostics' data migrate with the particles.
      const bool history = sim.system.domain() && !method.history(sim.state).empty();
      const std::vector<State<D>*> carried = sim.system.domain() ? sim.carried() : std::vector<State<D>*>{};
      method.look_ahead(sim.system, sim.state, dt);
      if (const auto perm = sim.system.begin_step(sim.state, carried); !perm.empty()) {
        detail::permute_all(sim, perm);
        method.sync(sim.system, sim.state, sim.time, false);
      }
      // Particles changed ranks without their history (a method that keeps none for them): it is made anew.
      if (sim.system.take_migrated() && !history) method.sync(sim.system, sim.state, sim.time, true);
      // A step that ends on a thermo row tallies the energy and virial the row reads.
      const bool row_ahead = adaptive ? lands && (target == thermo_at || target == stage_end) : k % stage.thermo_every == 0 || k == stage.steps;
      sim.system.tally_evaluations(row_ahead && method.evaluates_at_end());
      const bool finite = method.advance(sim.system, sim.state, good, sim.time, dt);
      sim.system.tally_evaluations(false);
      ++sim.step;
      at.done = k;
      // Time from the step count, not by summing dt, so that rows of runs with different dt
      // fall on the same times without accumulated round-off; an adaptive step lands on its
      // output times exactly.
      sim.time = !adaptive ? at.stage_start + double(k) * stage.dt : lands ? target : sim.time + dt;
      bool changed = sim.system.after_step(sim.time, sim.state), any = changed;
      for (auto& o : sim.operations) {
        if (!o.runs_in(stage.name)) continue;
        // (An operation on the whole simulation: under a decomposition gathered on every rank,
        // applied alike on each, and cut anew, as at a checkpoint; the state before the step
        // is then another rank's share, and no last good frame.)
        const bool gather = sim.redecompose && o.op->whole(sim.time);
        if (gather) sim.system.gather_whole(sim.state, sim.carried());
        changed = o.op->apply(sim.system, sim.state, sim.time) || changed;
        if (const auto parents = sim.system.take_remap(); !parents.empty()) detail::permute_all(sim, parents);  // rezoned
        if (gather) {
          sim.redecompose(sim);
          good = State<D>(0, sim.state.layout());
        }
        any = true;
      }
      if (any) {
        sim.system.forget_displacement();  // an operation may have moved particles
        method.sync(sim.system, sim.state, sim.time, changed);
      }
      // Every stop below, and the signal and the checkpoint clock further down, is decided on
      // every rank alike (System::any), in one reduction after the step: the step's checks, then
      // what the run was told meanwhile.
      const long bad = finite && !any ? -1 : detail::first_non_finite(sim.state);
      const auto [local, who] = sim.system.evaluated_signal_rate();
      const auto v = sim.system.violation(sim.time, sim.state);
      const bool clock_due = sim.checkpoint_seconds > 0.0 && std::chrono::duration<double>(clock::now() - last_checkpoint).count() >= sim.checkpoint_seconds;
      const auto [non_finite, too_fast, through_wall, interrupted, checkpoint_due] =
          sim.system.any(std::array<bool, 5>{bad >= 0, local * dt > sim.limits.max_courant, bool(v), observer.interrupted(), clock_due});
      if (non_finite) {
        return stop({"non-finite position, velocity or variable", sim.step, id(bad), "reduce the time step, or look for overlapping particles"}, &good);
      }
      if (too_fast) {
        // The evaluation's rate decides; the particle, where it did not say, from the state now.
        const double rate = sim.system.max_over_ranks(local);
        const long where = local < rate ? -1 : who >= 0 || sim.system.domain() ? who : sim.system.signal_rate(sim.time, sim.state).second;
        return stop(*detail::courant_stop(sim, dt, {rate, where}), &good);
      }
      if (through_wall) {
        return stop({v ? v->second : "a particle went through a wall on another rank", sim.step, v ? id(long(v->first)) : -1,
                     "the particle went through the wall: reduce the time step or stiffen the wall"},
                    &good);
      }
      if (adaptive) sim.next_dt = detail::adaptive_step(sim, stage.dt, false);  // (the method's last evaluation: of the state now, or near it)
      for (auto& d : sim.diagnostics) d->after_step(sim.system, sim.state, sim.time, dt);

      // (A minimiser's stage ends where it converges; an adaptive one where it lands on its end.)
      const bool last = adaptive ? lands && target == stage_end : k == stage.steps || method.finished();
      if (last && !adaptive) at.done = stage.steps;  // so that a checkpoint from here goes on with the next stage
      if ((adaptive ? lands && target == thermo_at : k % stage.thermo_every == 0) || last) {
        const ThermoRow row = measure(sim);
        if (!std::isfinite(row.total())) return stop({"non-finite energy", sim.step, -1, "reduce the time step"}, &good);
        if (sim.limits.energy_growth > 0.0 && std::abs(row.total() - at.start_total) > sim.limits.energy_growth * energy_scale) {
          return stop({fmt::format("energy blow-up: |E - E0| = {:.4g} exceeds limits.energy_growth = {:.4g} times {:.4g}",
                                   std::abs(row.total() - at.start_total), sim.limits.energy_growth, energy_scale),
                       sim.step, -1, "reduce the time step, or raise limits.energy_growth if the energy is meant to change"},
                      &good);
        }
        if (auto s = detail::courant_stop(sim, dt)) return stop(std::move(*s), &good);
        output([&] { observer.thermo(row); });
      }
      const bool framed = (adaptive ? lands && target == frame_at && stage.frame_interval > 0.0 : stage.frame_every && k % stage.frame_every == 0) || last;
      if (framed) output([&] { observer.frame(sim.system, sim.state, sim.step, sim.time); });
      if (interrupted) {
        checkpoint(at);
        return stop({"interrupted", sim.step, -1,
                     "the run was asked to stop (SIGINT or SIGTERM); its output up to here is complete, and spam-run --restart OUT goes on"},
                    framed ? nullptr : &sim.state);
      }
      // (Under a decomposition the ranks' clocks agree to take it when any says: System::any.)
      if ((sim.checkpoint_every && sim.step % sim.checkpoint_every == 0) || checkpoint_due) {
        output([&] { checkpoint(at); });
        last_checkpoint = clock::now();
      }
      if (const auto now = clock::now(); now - last_progress > std::chrono::milliseconds(500)) {
        last_progress = now;
        observer.progress(sim.fraction_done(), double(sim.step) / seconds());
      }
      if (last) break;
    }
  }
  output([&] { checkpoint(at); });
  result.steps = sim.step;
  result.wall_seconds = seconds();
  observer.progress(1.0, double(sim.step) / std::max(result.wall_seconds, 1e-9));
  return result;
}

}  // namespace spam
