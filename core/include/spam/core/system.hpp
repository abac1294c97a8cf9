#pragma once
// The model f(t, y) of a scene: box, particle bookkeeping, the sum of terms and the shared
// neighbour list. Integrators call rates(); the run loop calls enter_stage() at each stage and
// begin_step() once per step.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "spam/core/archive.hpp"
#include "spam/core/domain.hpp"
#include "spam/core/parallel.hpp"
#include "spam/core/term.hpp"

namespace spam {

template <int D>
class System {
 public:
  /// The neighbour list's Verlet skin: `skin`, or where none is given kSkinFraction of the
  /// largest cutoff (LAMMPS's 0.3 sigma at a Lennard-Jones cutoff of 2.5 sigma is 12%).
  static constexpr double kSkinFraction = 0.1;
  System(Box<D> box, Particles particles, double mass, std::optional<double> skin)
      : box_(box), particles_(std::move(particles)), mass_(mass), skin_(skin) {}

  /// Adds a term, active in the named stages only (every stage if `stages` is empty).
  void add(std::unique_ptr<Term<D>> term, std::vector<std::string> stages = {}) {
    if (term->cutoff() > 0.0) {
      const double rc = std::max(term->cutoff(), neighbours_ ? neighbours_->cutoff() : 0.0);
      neighbours_.emplace(rc, skin_ ? *skin_ : kSkinFraction * rc);
    }
    // Conservative terms run first (so that their forces can be handed to the terms that need
    // them), constraints last (so that they see, and may overwrite, every other term's rates).
    needs_forces_ = needs_forces_ || term->traits().needs_forces;
    const int p = phase(*term);
    const auto at = std::find_if(terms_.begin(), terms_.end(), [&](const Entry& e) { return phase(*e.term) > p; });
    terms_.insert(at, Entry{std::move(term), std::move(stages), true});
    collect_constraints();
  }

  /// The layout every term asked for, in term order. Throws std::invalid_argument if two terms
  /// ask for variables of the same name.
  StateLayout layout() const {
    StateLayout all;
    for (const Entry& e : terms_) {
      const StateLayout l = e.term->variables();
      for (const auto& v : l.fields) push_unique(all.fields, v);
      for (const auto& v : l.globals) push_unique(all.globals, v);
    }
    return all;
  }
  void bind(const State<D>& y) {
    for (Entry& e : terms_) e.term->bind(y);
  }

  /// Activates the terms of this stage, and sets the periodicity of the box if given.
  void enter_stage(const std::string& stage, const std::optional<std::array<bool, D>>& periodic = std::nullopt) {
    for (Entry& e : terms_) e.active = e.stages.empty() || std::find(e.stages.begin(), e.stages.end(), stage) != e.stages.end();
    collect_constraints();
    if (periodic && *periodic != box_.periodic) {
      box_.periodic = *periodic;
      if (neighbours_) neighbours_->check_box(box_);
      unsorted_rebuild_ = true;  // rebuild (and re-sort) for the new geometry at the next step
    }
  }

  /// f(t, y): dx/dt = v, then every active term's contribution.
  void rates(double t, const State<D>& y, State<D>& dydt) { evaluate(t, y, dydt, false, true, true); }

  /// rates() but for dx/dt, which is left as it was: for an integrator that uses only dv/dt (and
  /// so admits no term that changes dx/dt), the pass that copies v is saved. With `cleared`, the
  /// caller has set the rest of dydt to 0 itself (in a pass over it that it made anyway).
  void accelerations(double t, const State<D>& y, State<D>& dydt, bool cleared = false) { evaluate(t, y, dydt, cleared, true, false); }

  /// The accelerations of every active term but the constraints (fixed, driven and moving
  /// particles), into a cleared dydt: the forces the rest of the model puts on particles whose
  /// motion the constraints prescribe (their loads).
  void unconstrained_accelerations(double t, const State<D>& y, State<D>& dydt) {
    parallel_for(dydt.data().size(), [&](std::size_t k) { dydt.data()[k] = 0.0; });
    evaluate(t, y, dydt, true, false, false);
  }

 private:
  // With `velocities`, dx/dt = v first (after the ghosts' refresh, so that a ghost's dx/dt - v is
  // what the pairs added to it: Domain::reverse).
  void evaluate(double t, const State<D>& y, State<D>& dydt, bool cleared, bool constraints, bool velocities) {
    refresh_ghosts(y);
    if (velocities) {
      const std::size_t m = std::size_t(D) * y.particles();
      parallel_copy(dydt.data().subspan(0, m), y.data().subspan(m, m));
    }
    refresh_neighbours(y);
    if (!cleared) {
      const std::span<double> after_dx = dydt.data().subspan(std::size_t(D) * y.particles());
      parallel_for(after_dx.size(), [=](std::size_t k) { after_dx[k] = 0.0; });
    }
    Context<D> c = context(t);
    if (tally_on_) c.tally = ++tally_counter_;
    auto e = terms_.begin();
    for (; e != terms_.end() && phase(*e->term) == 0; ++e) {
      if (e->active) e->term->add_rates(c, y, dydt);
    }
    if (needs_forces_) {
      forces_ = mass_ * dydt.v();
      laplacian_.assign(y.particles(), 0.0);
      for (const Entry& c0 : terms_) {
        if (c0.active && phase(*c0.term) == 0) c0.term->add_laplacian(c, y, laplacian_);
      }
      c.forces = &forces_;
      c.laplacian = &laplacian_;
    }
    for (; e != terms_.end(); ++e) {
      if (e->active && (constraints || phase(*e->term) < 2)) e->term->add_rates(c, y, dydt);
    }
    if (domain_) domain_->reverse(dydt, term_changing_dxdt() ? &y : nullptr);
    if (track_step_) {  // the largest |dv/dt| of the own particles, for an adaptive step
      const auto a = dydt.v();
      max_acceleration_ = parallel_max(owned(y), [&](std::size_t begin, std::size_t end) {
        double m = 0.0;
        for (std::size_t i = begin; i < end; ++i) m = std::max(m, a.col(Eigen::Index(i)).squaredNorm());
        return m;
      });
      max_acceleration_ = std::sqrt(max_acceleration_);
    }
    if (c.tally) {
      tally_stamp_ = c.tally;
      const std::span<const double> x = y.data().subspan(0, std::size_t(D) * y.particles());
      tally_x_.assign(x.begin(), x.end());
    }
    ++evaluations_;
  }

 public:
  /// The conservative forces F = -grad Phi and Laplacians grad_i^2 Phi at y (Eq. 5's ingredients).
  void configurational(double t, const State<D>& y, Columns<D>& forces, std::vector<double>& laplacian) {
    refresh_ghosts(y);
    refresh_neighbours(y);
    State<D> dydt(y.particles(), y.layout());
    const Context<D> c = context(t);
    laplacian.assign(y.particles(), 0.0);
    for (const Entry& e : terms_) {
      if (!e.active || phase(*e.term) != 0) continue;
      e.term->add_rates(c, y, dydt);
      e.term->add_laplacian(c, y, laplacian);
    }
    if (domain_) {
      domain_->reverse(dydt);
      domain_->reverse(std::span<double>(laplacian), 1);
    }
    forces = dydt.v();
    for (std::size_t i = 0; i < y.particles(); ++i) forces.col(Eigen::Index(i)) *= mass(i);
  }

  /// The active terms' potential energy at y, summed over the ranks: where a term tallied it in
  /// an evaluation of this very state (tally_evaluations), that sum, else a pass of its own.
  double potential_energy(double t, const State<D>& y) {
    double u = 0.0;
    over_terms(t, y, true, [&](double tu, const auto&) { u += tu; }, [&](const Context<D>& c, const Term<D>& term) { u += term.potential_energy(c, y); });
    return domain_ ? domain_->comm().sum(u) : u;
  }
  /// The active terms' virial at y (Term::add_virial); its total alone, where a term tallied it
  /// in an evaluation of this state, from that tally.
  void virial(double t, const State<D>& y, Virial<D>& w) {
    const bool total = w.per_particle.empty() && !w.on_pair && !w.on_particle;
    over_terms(t, y, total, [&](double, const auto& tw) { w.total += tw; }, [&](const Context<D>& c, const Term<D>& term) { term.add_virial(c, y, w); });
  }
  /// Whether the rates evaluations from now on tally the terms' energy and virial beside the
  /// forces (Context::tally): on for a step that ends on a thermo row, where the method's last
  /// evaluation is of the state it ends in (Integrator::evaluates_at_end), so that the row reads
  /// the sums instead of passing over the pairs again.
  void tally_evaluations(bool on) { tally_on_ = on; }
  /// How many terms' energies and virials were read from tallies so far (for tests and profiles).
  std::size_t tallies_read() const { return tallies_read_; }
  /// The first term of the model, active or not, whose interparticle forces report no virial.
  std::string term_without_virial() const {
    for (const Entry& e : terms_) {
      if (e.term->traits().interparticle && !e.term->has_virial()) return std::string(e.term->name());
    }
    return {};
  }
  /// Energy stored in thermostat variables (total + reservoir is conserved by Nose-Hoover).
  /// (Of the terms' global variables, which every rank holds alike: not summed over the ranks.)
  double reservoir_energy(double t, const State<D>& y) { return sum_over_terms(t, y, &Term<D>::reservoir_energy, false); }
  bool has_reservoir() const {
    return std::any_of(terms_.begin(), terms_.end(), [](const Entry& e) { return e.term->traits().reservoir; });
  }

  double kinetic_energy(const State<D>& y) const {
    const std::size_t n = owned(y);
    double k = 0.0;
    if (particles_.mass.empty()) {
      k = 0.5 * mass_ * y.v().leftCols(Eigen::Index(n)).squaredNorm();
    } else {
      for (std::size_t i = 0; i < n; ++i) k += 0.5 * particles_.mass[i] * y.v().col(Eigen::Index(i)).squaredNorm();
    }
    return domain_ ? domain_->comm().sum(k) : k;
  }

  /// Spatial decomposition (core/domain.hpp): from a state every rank built whole, keeps this
  /// rank's particles; the ghosts come at the first step. Every call after this one is
  /// collective: each rank makes the same calls in the same order.
  /// The `companions` (states of as many particles: an integrator's per-particle history, a
  /// diagnostic's data) and the terms' (Term::companions) keep the same rows.
  void decompose(std::shared_ptr<Domain<D>> domain, State<D>& y, std::span<State<D>* const> companions = {}) {
    domain_ = std::move(domain);
    if (previous_) domain_->carry_statistics(*std::exchange(previous_, nullptr));  // (cut anew at a checkpoint)
    domain_->distribute(y, particles_, box_, with_terms(companions));
    unsorted_rebuild_ = true;
    measured_.reset();
    at_begin_.reset();
    bound_.reset();
    last_displacement_ = 0.0;
  }
  /// Undoes decompose() (collective): every rank gets every rank's own particles, in the order of
  /// their ids, in y, the particles and the companions (their globals are every rank's alike),
  /// and the neighbour list is built for them in the whole box. The simulation is then the one
  /// process's, for a checkpoint in its format; decompose() cuts it anew. Nothing without a domain.
  void gather_whole(State<D>& y, std::span<State<D>* const> companions = {}) {
    if (!domain_) return;
    domain_->gather_whole(y, particles_, with_terms(companions));
    previous_ = std::move(domain_);
    if (neighbours_) neighbours_->build(box_, std::as_const(y).x());
    unsorted_rebuild_ = true;
    measured_.reset();
    at_begin_.reset();
    bound_.reset();
    last_displacement_ = 0.0;
  }
  const Domain<D>* domain() const { return domain_.get(); }
  /// The particles [0, owned) of y that are this rank's own (all of them without a domain).
  std::size_t owned(const State<D>& y) const { return domain_ ? domain_->owned() : y.particles(); }
  /// Whether b holds on any rank (b itself without a domain): a decision every rank must share.
  bool any(bool b) const { return domain_ ? domain_->comm().any(b) : b; }
  /// The same for several decisions at once, in one reduction (each is a point where the ranks
  /// wait for each other: on a loaded machine, a wait for a rank the scheduler has set aside).
  template <std::size_t N>
  std::array<bool, N> any(std::array<bool, N> b) const {
    if (!domain_) return b;
    std::array<double, N> v{};
    for (std::size_t k = 0; k < N; ++k) v[k] = b[k] ? 1.0 : 0.0;
    domain_->comm().max(std::span<double>(v));
    for (std::size_t k = 0; k < N; ++k) b[k] = v[k] > 0.0;
    return b;
  }
  /// The largest of v over the ranks.
  double max_over_ranks(double v) const { return domain_ ? domain_->comm().max(v) : v; }
  /// Every rank's values summed, in place (unchanged without a domain).
  void sum_over_ranks(std::span<double> values) const {
    if (domain_) domain_->comm().sum(values);
  }
  /// Adds each ghost's `width` values to its owner's and clears the ghost's (Domain::reverse): a
  /// diagnostic's pair sum completed on the owners. Nothing without a domain.
  void add_ghosts_to_owners(std::span<double> values, std::size_t width) {
    if (domain_) domain_->reverse(values, width);
  }
  /// Every rank's values, one after another, at rank 0, which writes the thermo rows (the other
  /// ranks get theirs back, for a value no one reads); unchanged without a domain.
  std::vector<double> gather_at_root(std::vector<double> mine) const {
    if (!domain_) return mine;
    std::vector<double> all = domain_->comm().gather(mine, 0);
    return domain_->comm().rank() == 0 ? all : mine;
  }
  /// The particles of every rank.
  std::size_t total_particles(const State<D>& y) const {
    return domain_ ? std::size_t(domain_->comm().sum(double(domain_->owned()))) : y.particles();
  }
  /// Under a domain, where some displacement has passed half the skin: raises `now` and `ahead`
  /// (the neighbour criterion's, now and after the next drift) to the displacement of the own
  /// particles near a face (Domain::face_displacement), which the criterion alone does not see
  /// across the face. v and a may be null (no drift ahead).
  void face_displacement(const double* x, const double* v, const double* a, double dt, double& now, double& ahead) const {
    if (!domain_) return;
    const auto f = domain_->face_displacement(x, v, a, dt);
    now = std::max(now, f[0]);
    ahead = std::max(ahead, f[1]);
  }
  /// Since the last call: the particles changed ranks (a rebuild under a domain), so that an
  /// integrator whose per-particle history did not go with them (it names none:
  /// Integrator::history) makes it anew.
  bool take_migrated() { return std::exchange(migrated_, false); }

  /// Lets every term set the variables that follow from the initial configuration (Term::prepare),
  /// but for the fields the initial conditions gave.
  void prepare(State<D>& y, const std::vector<std::string>& given = {}) {
    refresh_neighbours(y);
    const Context<D> c = context(0.0);
    for (const Entry& e : terms_) e.term->prepare(c, y, given);
  }

  /// Every active term's projection after a step (Term::after_step); true if any changed y.
  bool after_step(double t, State<D>& y) {
    if (std::none_of(terms_.begin(), terms_.end(), [](const Entry& e) { return e.active && e.term->traits().projects; })) return false;
    refresh_neighbours(y);
    const Context<D> c = context(t);
    bool changed = false;
    for (const Entry& e : terms_) {
      if (e.active) changed = e.term->after_step(c, y) || changed;
    }
    if (changed) measured_.reset();
    return changed;
  }

  /// The largest signal rate any active term found at its last evaluation
  /// (Term::evaluated_signal_rate), and where.
  std::pair<double, long> evaluated_signal_rate() const {
    std::pair<double, long> best{0.0, -1};
    for (const Entry& e : terms_) {
      if (e.active) best = std::max(best, e.term->evaluated_signal_rate());
    }
    return best;
  }

  /// Asks every term and the evaluation itself to measure what an adaptive step needs
  /// (step_limits); once, before the run.
  void track_step_limits() {
    track_step_ = true;
    for (const Entry& e : terms_) e.term->track_step_limits();
  }
  /// The active terms' step limits at the last evaluation (on this rank): the fastest signal and
  /// diffusion rates, the shortest kernel range; and the largest acceleration |dv/dt| of the own
  /// particles then (after track_step_limits).
  StepLimits step_limits() const {
    StepLimits l;
    for (const Entry& e : terms_) {
      if (!e.active) continue;
      const StepLimits t = e.term->step_limits();
      if (t.range <= 0.0) continue;
      l.range = l.range > 0.0 ? std::min(l.range, t.range) : t.range;
      l.signal = std::max(l.signal, t.signal);
      l.diffusion = std::max(l.diffusion, t.diffusion);
    }
    return l;
  }
  double evaluated_acceleration() const { return max_acceleration_; }

  /// The largest signal rate of any active term (Term::signal_rate) and where it is reached.
  std::pair<double, long> signal_rate(double t, const State<D>& y) {
    refresh_ghosts(y);
    refresh_neighbours(y);
    const Context<D> c = context(t);
    std::pair<double, long> best{0.0, -1};
    for (const Entry& e : terms_) {
      if (e.active) best = std::max(best, e.term->signal_rate(c, y));
    }
    return best;
  }

  /// Every active term's per-particle arrays for a frame (Term::particle_arrays).
  std::vector<std::pair<std::string, std::vector<double>>> particle_arrays(double t, const State<D>& y) {
    refresh_ghosts(y);
    refresh_neighbours(y);
    const Context<D> c = context(t);
    std::vector<std::pair<std::string, std::vector<double>>> out;
    for (const Entry& e : terms_) {
      if (!e.active) continue;
      for (auto& a : e.term->particle_arrays(c, y)) out.push_back(std::move(a));
    }
    return out;
  }

  /// Every active term's observables (Term::observables).
  std::vector<std::pair<std::string, double>> observables(double t, const State<D>& y) {
    refresh_ghosts(y);
    refresh_neighbours(y);
    const Context<D> c = context(t);
    std::vector<std::pair<std::string, double>> out;
    for (const Entry& e : terms_) {
      if (!e.active) continue;
      for (auto& o : e.term->observables(c, y)) out.push_back(std::move(o));
    }
    return out;
  }

  /// The first violation any active term reports (a particle through a wall), if any.
  std::optional<std::pair<std::size_t, std::string>> violation(double t, const State<D>& y) const {
    const Context<D> c = context(t);
    for (const Entry& e : terms_) {
      if (!e.active) continue;
      if (auto v = e.term->violation(c, y)) return v;
    }
    return {};
  }

  /// At the start of a step: if the neighbour list is stale, or would go stale within the
  /// coming step, wrap periodic positions, put the particles in cell order and rebuild. Returns
  /// the permutation applied (empty if none; held by the neighbour list until its next sort),
  /// which the caller passes on to an integrator that keeps per-particle history.
  ///
  /// The look-ahead: if the largest displacement since the build, plus its growth over the last
  /// step (the displacement the coming step will likely reach; an integrator that knows it says
  /// so, measured_displacement), exceeds half the skin, rebuild now. Positions inside the step
  /// (RK4 stages, Gear's prediction) then mostly stay within the
  /// skin; where one does not, the list is rebuilt mid-step without reordering, and the
  /// particles are re-sorted at the next rebuild due here (cell order only serves the memory
  /// locality, never the correctness of the list).
  /// Under a domain, `companions` (states of as many particles: the method's per-particle
  /// history, Integrator::history; the diagnostics' data) and the terms' migrate and are
  /// reordered with the particles.
  std::span<const std::size_t> begin_step(State<D>& y, std::span<State<D>* const> companions = {}) {
    if (!neighbours_) return {};
    const std::optional<Displacement> measured = std::exchange(measured_, std::nullopt);
    const double d = measured ? measured->now : neighbours_->max_displacement(std::as_const(y).x());
    const double growth = std::isfinite(d) ? std::max(d - last_displacement_, 0.0) : 0.0;
    const double ahead = measured ? measured->ahead : d + growth;
    if (domain_) return begin_distributed_step(y, d, unsorted_rebuild_ || !(ahead <= 0.5 * neighbours_->skin()), companions);
    if (!unsorted_rebuild_ && ahead <= 0.5 * neighbours_->skin()) {
      last_displacement_ = d;
      at_begin_ = d;
      return {};
    }
    auto x = y.x();
    parallel_for(std::size_t(x.cols()), [&](std::size_t i) { x.col(Eigen::Index(i)) = box_.wrap(x.col(Eigen::Index(i))); });
    const std::span<const std::size_t> perm = neighbours_->sort_and_build(box_, std::as_const(y).x(), [&](std::span<const std::size_t> p) {
      y.permute(p);
      reorder(p);
      return std::as_const(y).x();
    });
    last_displacement_ = 0.0;
    at_begin_ = 0.0;
    unsorted_rebuild_ = false;
    ++sorts_;
    return perm;
  }

  /// An integrator that has moved every particle by at most `most` since begin_step() (Verlet's
  /// drift) says so: the neighbour check of the coming rate evaluation is then the bound
  /// "displacement at begin_step() + most", and only where it passes half the skin a pass over
  /// the particles. Once per begin_step(), for that one check; every other check is the pass.
  void moved_at_most(double most) {
    if (at_begin_) bound_ = *at_begin_ + most;
    at_begin_.reset();
  }

  /// An integrator whose last pass of the step reads every position anyway (Verlet's second
  /// kick) measures there the largest displacement since the neighbour build, from
  /// build_positions(), exactly as NeighbourList::max_displacement() would (or, where that passes
  /// half the skin, the list's pair bound, NeighbourList::staleness), and hands it to the
  /// next begin_step(), which then makes no pass of its own. Whatever moves particles in
  /// between (a projection, a step operation) makes the run loop call forget_displacement().
  /// `ahead` is the displacement the next step's drift will reach if nothing changes the state
  /// or the step in between (Verlet computes it in the same pass): begin_step() then takes it in
  /// place of its look-ahead, and rebuilds just before the step that would pass half the skin,
  /// as LAMMPS does. It decides only when to rebuild: the check before the rate evaluation
  /// stays moved_at_most()'s bound, so a wrong `ahead` costs time, never a missed pair.
  struct Displacement {
    double now, ahead;
  };
  void measured_displacement(double d, double ahead) { measured_ = Displacement{d, ahead}; }
  void forget_displacement() { measured_.reset(); }
  std::optional<Displacement> pending_displacement() const { return measured_; }
  /// The positions of the last neighbour build (D per particle), or null if there is none for
  /// n particles (then begin_step() measures for itself).
  const double* build_positions(std::size_t n) const {
    if (!neighbours_ || neighbours_->builds() == 0 || std::size_t(neighbours_->reference_positions().cols()) != n) return nullptr;
    return neighbours_->reference_positions().data();
  }

  /// Reorders the particle bookkeeping and every term's per-particle data (new k = old perm[k]),
  /// but not a state: begin_step() permutes its y, a checkpoint restore brings its own.
  void reorder(std::span<const std::size_t> perm) {
    particles_.permute(perm);
    for (Entry& e : terms_) e.term->permute(perm);
  }

  /// Checkpoints: the neighbour list and the counters that decide when it is rebuilt and sorted,
  /// so that a restored run rebuilds at the same steps, with the same pair order, as the
  /// original. Call load() after enter_stage() for the checkpoint's stage.
  void save(ArchiveWriter& w) const {
    w.section("system");
    w.u64(evaluations_);
    w.u64(sorts_);
    w.f64(last_displacement_);
    w.boolean(unsorted_rebuild_);
    // Verlet's measurement for the next begin_step(), which decides on it where a run that
    // measures for itself might rebuild a step sooner or later.
    w.boolean(bool(measured_));
    if (measured_) {
      w.f64(measured_->now);
      w.f64(measured_->ahead);
    }
    w.boolean(bool(neighbours_));
    if (!neighbours_) return;
    w.u64(neighbours_->builds());
    const ConstColumnsMap<D> ref = neighbours_->reference_positions();
    w.array(std::span<const double>(ref.data(), std::size_t(ref.size())));
  }
  void load(ArchiveReader& r) {
    r.section("system");
    evaluations_ = r.u64("rate evaluations");
    sorts_ = r.u64("sorts");
    last_displacement_ = r.f64("displacement since the neighbour build");
    at_begin_.reset();
    bound_.reset();
    measured_.reset();
    unsorted_rebuild_ = r.boolean("unsorted rebuild");
    if (r.boolean("measured displacement")) {
      const double now = r.f64("measured displacement"), ahead = r.f64("displacement ahead");
      if (!(now >= 0.0 && std::isfinite(now) && ahead >= 0.0 && std::isfinite(ahead))) r.fail("measured displacement: not a finite non-negative number");
      measured_ = Displacement{now, ahead};
    }
    if (r.boolean("neighbour list") != bool(neighbours_)) r.fail("the case and the checkpoint disagree on the neighbour list");
    if (!neighbours_) return;
    const std::size_t builds = r.u64("neighbour builds");
    const std::vector<double> ref = r.array<double>("neighbour reference positions");
    if (ref.size() != 0 && ref.size() != std::size_t(D) * particles_.size()) r.fail("neighbour reference positions: wrong count");
    if ((builds == 0) != ref.empty()) r.fail("neighbour reference positions: inconsistent with the build count");
    if (!std::all_of(ref.begin(), ref.end(), [](double v) { return std::isfinite(v); })) r.fail("neighbour reference positions: not finite");
    Columns<D> x(D, Eigen::Index(ref.size() / D));
    std::copy(ref.begin(), ref.end(), x.data());
    neighbours_->restore(box_, x, builds);
  }

  /// The first term that makes dx/dt differ from v, or null.
  const Term<D>* term_changing_dxdt() const {
    for (const Entry& e : terms_) {
      if (e.term->traits().changes_dxdt) return e.term.get();
    }
    return nullptr;
  }

  /// Every term, in evaluation order.
  std::vector<const Term<D>*> terms() const {
    std::vector<const Term<D>*> out;
    for (const Entry& e : terms_) out.push_back(e.term.get());
    return out;
  }
  /// The terms that act in stage `stage` (those without a `stages` list act in every one).
  std::vector<const Term<D>*> terms_in(const std::string& stage) const {
    std::vector<const Term<D>*> out;
    for (const Entry& e : terms_)
      if (e.stages.empty() || std::find(e.stages.begin(), e.stages.end(), stage) != e.stages.end()) out.push_back(e.term.get());
    return out;
  }

  const Box<D>& box() const { return box_; }
  const Particles& particles() const { return particles_; }
  const NeighbourList<D>* neighbours() const { return neighbours_ ? &*neighbours_ : nullptr; }
  /// The neighbour list, rebuilt first if it is stale for y (for diagnostics that walk it
  /// between steps). Null when no term has a cutoff.
  const NeighbourList<D>* neighbours_for(const State<D>& y) {
    refresh_ghosts(y);  // (a diagnostic reads the ghosts' positions too)
    refresh_neighbours(y);
    return neighbours();
  }
  /// The scene's mass (every particle's, unless rezoned), and particle i's.
  double mass() const { return mass_; }
  double mass(std::size_t i) const { return particles_.mass.empty() ? mass_ : particles_.mass[i]; }

  /// Rezoning: replaces the particle set. New particle k descends from old particle parent[k]
  /// (terms, which must be able to carry unequal masses, remap their per-particle data with it
  /// as with a permutation); y is the new state. The neighbour list is rebuilt and the particles
  /// re-sorted at the next step.
  void remap(Particles particles, std::span<const std::size_t> parent) {
    particles_ = std::move(particles);
    for (Entry& e : terms_) e.term->permute(parent);
    unsorted_rebuild_ = true;  // the list (built for another count) is rebuilt when next used
    last_displacement_ = 0.0;
    at_begin_.reset();
    bound_.reset();
    measured_.reset();
    remapped_.assign(parent.begin(), parent.end());
  }
  /// The parent map of the last remap() (empty if none since the last call), for the run loop
  /// to pass on to the integrator and the diagnostics.
  std::vector<std::size_t> take_remap() { return std::exchange(remapped_, {}); }
  std::size_t evaluations() const { return evaluations_; }
  /// Rebuilds that also put the particles in cell order.
  std::size_t sorts() const { return sorts_; }

 private:
  struct Entry {
    std::unique_ptr<Term<D>> term;
    std::vector<std::string> stages;  // empty: every stage
    bool active;
  };

  Context<D> context(double t) const {
    Context<D> c{domain_ ? list_box_ : box_, particles_, neighbours(), mass_, t};
    c.whole = &box_;
    c.constraints = constraints_;
    if (domain_) {
      c.owned = domain_->owned();
      c.halo = domain_.get();
    }
    return c;
  }
  // begin_step() under a domain: the ranks rebuild together, where any of them must. A rebuild
  // migrates the particles, puts each rank's own in cell order, appends the ghosts and builds
  // the list on all, the ghosts' rows emptied (Domain).
  std::span<const std::size_t> begin_distributed_step(State<D>& y, double d, bool due, std::span<State<D>* const> given) {
    if (!domain_->comm().any(due)) {
      last_displacement_ = d;
      at_begin_ = d;
      return {};
    }
    const std::vector<State<D>*> companions = with_terms(given);
    list_box_ = domain_->list_box(box_);
    domain_->balance(y, box_);
    domain_->migrate(y, particles_, box_, companions);
    const auto reorder = [&](std::span<const std::size_t> p) {
      y.permute(p);
      for (State<D>* c : companions) c->permute(p);
      particles_.permute(p);
      domain_->reorder(p);
    };
    const bool slabs_on_top = domain_->slab_axis() == D - 1;
    const double face = slabs_on_top ? domain_->upper_face() : 0.0;
    if (slabs_on_top && std::isfinite(face)) {
      // Slabs on the highest axis with a cell face at the slab's: in cell order the ghosts
      // follow the own particles, and the list is built sorted, on its quick path.
      domain_->add_ghosts(y, particles_, companions);
      neighbours_->split_at(D - 1, face);
      neighbours_->sort_and_build(list_box_, std::as_const(y).x(), [&](std::span<const std::size_t> p) {
        reorder(p);
        return std::as_const(y).x();
      });
      if (!domain_->ghosts_last()) {  // a ghost in an own particle's cell (round-off at the face)
        reorder(domain_->own_first(y.particles()));
        neighbours_->build(list_box_, std::as_const(y).x());
      }
    } else {  // the own particles in cell order, the ghosts after them
      reorder(neighbours_->cell_order(list_box_, std::as_const(y).x()));
      domain_->add_ghosts(y, particles_, companions);
      neighbours_->build(list_box_, std::as_const(y).x());
    }
    neighbours_->keep_rows(domain_->owned());
    domain_->mark_positions(y);
    last_displacement_ = 0.0;
    at_begin_ = 0.0;
    unsorted_rebuild_ = false;
    migrated_ = true;
    ++sorts_;
    return {};
  }
  // Under a domain, the ghosts from their owners before an evaluation. They are a cache of other
  // ranks' particles, not this rank's variables, so a const state's ghosts are written.
  void refresh_ghosts(const State<D>& y) {
    if (domain_) domain_->forward(const_cast<State<D>&>(y));
  }
  // The companions given, then every term's (Term::companions).
  std::vector<State<D>*> with_terms(std::span<State<D>* const> given) const {
    std::vector<State<D>*> all(given.begin(), given.end());
    for (const Entry& e : terms_)
      for (State<D>* c : e.term->companions()) all.push_back(c);
    return all;
  }
  void collect_constraints() {
    constraints_.clear();
    for (const Entry& e : terms_)
      if (e.active && phase(*e.term) == 2) constraints_.push_back(e.term.get());
  }
  // 0: conservative forces, 1: other terms, 2: constraints.
  static int phase(const Term<D>& t) {
    const TermTraits tr = t.traits();
    return tr.constraint ? 2 : tr.conservative ? 0 : 1;
  }
  static void push_unique(std::vector<std::string>& names, const std::string& v) {
    if (std::find(names.begin(), names.end(), v) != names.end()) {
      throw std::invalid_argument("two terms carry a variable named " + v + "; give them different names");
    }
    names.push_back(v);
  }
  // Each active term's share at y: take(energy, virial) from its tally where it has one for y
  // (and `may_tally`), else pass(context, term). The ghosts are refreshed first (the last
  // evaluation may have been at another state: RK4's stages); the neighbour list only before a
  // pass, in one process (under a domain always: a rebuild is decided with the other ranks).
  template <class Take, class Pass>
  void over_terms(double t, const State<D>& y, bool may_tally, Take&& take, Pass&& pass) {
    refresh_ghosts(y);
    bool fresh = domain_ != nullptr;
    if (fresh) refresh_neighbours(y);
    const bool tallied = may_tally && tally_matches(y);
    const Context<D> c = context(t);
    for (const Entry& e : terms_) {
      if (!e.active) continue;
      double tu = 0.0;
      typename Virial<D>::Matrix tw;
      if (tallied && e.term->tallied(tally_stamp_, tu, tw)) {
        take(tu, tw);
        ++tallies_read_;
        continue;
      }
      if (!fresh) {
        refresh_neighbours(y);
        fresh = true;
      }
      pass(c, *e.term);
    }
  }
  // The last tallied evaluation was of y: bit for bit the same positions, ghosts included (a
  // term tallies only what depends on positions alone, Term::tallied; the time is not compared,
  // since an integrator's t + dt and the run's row time may differ in the last bit). Anything
  // that moved a particle since (a reflection, a migration, another state such as an RK4 stage)
  // fails it, and the terms pass over y instead.
  bool tally_matches(const State<D>& y) const {
    const std::size_t m = std::size_t(D) * y.particles();
    return tally_stamp_ != 0 && tally_x_.size() == m && std::memcmp(tally_x_.data(), y.data().data(), m * sizeof(double)) == 0;
  }
  // The active terms' f, summed over the ranks unless `over_ranks` is false.
  double sum_over_terms(double t, const State<D>& y, double (Term<D>::*f)(const Context<D>&, const State<D>&) const, bool over_ranks = true) {
    refresh_ghosts(y);
    refresh_neighbours(y);
    const Context<D> c = context(t);
    double u = 0.0;
    for (const Entry& e : terms_) {
      if (e.active) u += (e.term.get()->*f)(c, y);
    }
    return domain_ && over_ranks ? domain_->comm().sum(u) : u;
  }
  // Within a step (e.g. between RK4 stages) the list is rebuilt without reordering if needed.
  void refresh_neighbours(const State<D>& y) {
    if (!neighbours_) return;
    const std::optional<double> bound = std::exchange(bound_, std::nullopt);
    if (domain_) {
      // Within a step the list is rebuilt on this rank alone, with the ghosts it has, while they
      // still cover every pair across the face (Domain::coverage: the halo has a skin to spare
      // for the methods that may rebuild within a step); Verlet never needs to.
      const bool bounded = bound && *bound <= 0.5 * neighbours_->skin();
      const bool stale = !bounded && neighbours_->needs_rebuild(y.x());
      double face = 0.0, ahead = 0.0;
      if (!bounded) face_displacement(y.x().data(), nullptr, nullptr, 0.0, face, ahead);
      if (domain_->comm().any(face > domain_->coverage())) {
        throw std::runtime_error("a particle near a face between ranks moved further within one step than the ghosts cover; reduce the time step");
      }
      if (stale) {
        neighbours_->build(list_box_, y.x());
        neighbours_->keep_rows(domain_->owned());
        unsorted_rebuild_ = true;  // and the ghosts made anew at the next step's start
      }
      return;
    }
    if (bound && *bound <= 0.5 * neighbours_->skin()) return;  // the list cannot have gone stale
    if (neighbours_->needs_rebuild(y.x())) neighbours_->build(box_, y.x());
  }

  Box<D> box_;
  Particles particles_;
  double mass_;
  std::optional<double> skin_;
  std::vector<Entry> terms_;
  std::vector<const Term<D>*> constraints_;  // the active constraints (Context::constraints)
  std::optional<NeighbourList<D>> neighbours_;
  std::size_t evaluations_ = 0;
  // Tallies (tally_evaluations): asked for, the stamps given out, the last tallied evaluation's
  // stamp and positions.
  bool tally_on_ = false;
  std::uint64_t tally_counter_ = 0, tally_stamp_ = 0;
  std::size_t tallies_read_ = 0;
  std::vector<double> tally_x_;
  std::size_t sorts_ = 0;
  double last_displacement_ = 0.0;  // largest displacement since the build, at the last step
  std::optional<double> at_begin_;  // the displacement at begin_step(), until moved_at_most() takes it
  std::optional<double> bound_;     // moved_at_most()'s bound, for the next neighbour check only
  std::optional<Displacement> measured_;  // measured_displacement(), for the next begin_step() only
  bool unsorted_rebuild_ = false;   // the box changed or the particles were remapped: rebuild and sort at the next step
  bool needs_forces_ = false;
  bool track_step_ = false;        // track_step_limits was called
  double max_acceleration_ = 0.0;  // at the last evaluation, when tracked
  std::vector<std::size_t> remapped_;
  std::shared_ptr<Domain<D>> domain_;  // null: one rank, every particle here
  std::shared_ptr<Domain<D>> previous_;  // the domain gather_whole() undid, whose statistics the next one carries on
  Box<D> list_box_;                    // under a domain, the box the list is built in (Domain::list_box)
  bool migrated_ = false;
  Columns<D> forces_;
  std::vector<double> laplacian_;
};

}  // namespace spam
