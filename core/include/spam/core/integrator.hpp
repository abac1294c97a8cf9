#pragma once
// Integrators see only y and f(t, y) (System::rates). They are interchangeable from the case
// file through the registry in integrators.hpp.
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "spam/core/archive.hpp"
#include "spam/core/parallel.hpp"
#include "spam/core/system.hpp"

namespace spam {

namespace detail {
/// out = a + s * b, elementwise over whole state vectors.
// Element by element, on the threads (each element computed alone: the same bits for any count).
inline void axpy(std::span<double> out, std::span<const double> a, double s, std::span<const double> b) {
  parallel_for(out.size(), [&](std::size_t k) { out[k] = a[k] + s * b[k]; });
}
}  // namespace detail

template <int D>
class Integrator {
 public:
  virtual ~Integrator() = default;
  virtual std::string_view name() const = 0;
  /// Rate evaluations per step (RK4: 4; Gear and Verlet: 1).
  virtual int evaluations_per_step() const = 0;
  /// Throws std::invalid_argument if this method cannot integrate the model (e.g. Verlet on a
  /// velocity-dependent model).
  virtual void check(const System<D>&) const {}
  /// (Re)starts the method at (t, y) with step dt: at the start of every stage.
  virtual void start(System<D>&, const State<D>&, double /*t*/, double /*dt*/) {}
  virtual void step(System<D>& s, State<D>& y, double t, double dt) = 0;
  /// The run loop's step: step() that also leaves the state it started from in `before` (to be
  /// written as the last good frame if this step fails), and says whether it has found the new y
  /// finite in passing (true: every entry is finite; false: not known, the caller checks). This
  /// default copies y and knows nothing; a method that writes a whole new state anyway (Verlet)
  /// can write it beside the old one and check it as it goes, sparing two passes over memory.
  virtual bool advance(System<D>& s, State<D>& y, State<D>& before, double t, double dt) {
    if (before.same_shape(y)) {
      parallel_copy(before.data(), y.data());
    } else {
      before = y;
    }
    step(s, y, t, dt);
    return false;
  }
  /// True where the step's last rate evaluation is of the state the step ends in (Verlet,
  /// leapfrog: at the new positions), so that a thermo row after it may read the energy and
  /// virial tallied there (System::tally_evaluations); RK4's and Gear's are not.
  virtual bool evaluates_at_end() const { return false; }
  /// True once the method has reached its goal (a minimiser's convergence): the stage ends there.
  virtual bool finished() const { return false; }
  /// What the method reports in run.json at the end of its stage (a minimiser: converged,
  /// iterations, force norm).
  virtual std::vector<std::pair<std::string, double>> results() const { return {}; }
  /// Particles were reordered (new k = old perm[k]): reorder any per-particle history.
  virtual void permute(std::span<const std::size_t>) {}
  /// The per-particle history of a step, as states of y's shape, for a decomposed domain to
  /// migrate with the particles (System::begin_step); empty where there is none, or none yet for
  /// y (then the method evaluates its history anew after a migration, sync).
  virtual std::vector<State<D>*> history(const State<D>&) { return {}; }
  /// Before a step of dt, ahead of System::begin_step: a method that can tell how far the step
  /// will move the particles says so (System::measured_displacement) where it has not yet.
  virtual void look_ahead(System<D>&, const State<D>&, double /*dt*/) {}
  /// A step operation changed y between steps; `rates_changed` is false when f is known to be
  /// unchanged (e.g. a periodic wrap).
  virtual void sync(System<D>&, const State<D>&, double /*t*/, bool /*rates_changed*/) {}
  /// Checkpoints: the history a step needs beyond y (none for one-step methods). load() gets the
  /// restored y and must leave the method exactly as save() found it.
  virtual void save(ArchiveWriter&) const {}
  virtual void load(ArchiveReader&, const State<D>& /*y*/) {}
};

}  // namespace spam
