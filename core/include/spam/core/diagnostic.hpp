#pragma once
// Diagnostics watch a run without changing it: extra thermo columns, results for run.json, and
// tables written at the end (Poincare sections, profiles). Some carry state of their own (the
// Lyapunov exponent's companion trajectory) and are told when particles are re-sorted.
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "spam/core/archive.hpp"
#include "spam/core/system.hpp"

namespace spam {

/// A CSV table a diagnostic hands to the output: OUT/<file>.
struct Table {
  std::string file;
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
};

/// A per-particle array a diagnostic adds to the frames (components values a particle).
struct ParticleArray {
  std::string name;
  int components = 1;
  std::vector<double> values;
};

template <int D>
class Diagnostic {
 public:
  virtual ~Diagnostic() = default;
  virtual std::string_view name() const = 0;
  /// Right on one rank's share of a decomposed domain (core/domain.hpp): it measures the rank's
  /// own particles (System::owned) and sums over ranks what it sums.
  virtual bool distributed() const { return false; }
  /// True for a diagnostic that samples every so many steps and weighs the samples alike: a time
  /// average only where the steps are equal, so that an adaptive step (AdaptiveStep) refuses it.
  virtual bool even_steps() const { return false; }
  /// At the start of every stage.
  virtual void start(System<D>&, const State<D>&, double /*t*/, double /*dt*/) {}
  /// After every step and its step operations; y is the state at time t.
  virtual void after_step(System<D>&, const State<D>&, double /*t*/, double /*dt*/) {}
  virtual void permute(std::span<const std::size_t>) {}
  /// Per-particle data the diagnostic keeps in the particles' order, as states of as many
  /// particles (any layout; a ghost's row is zero). Under a decomposition they travel with the
  /// particles: migrated with them at rebuilds, gathered at checkpoints (System::begin_step's
  /// companions), so that a diagnostic that names its data here can be distributed.
  virtual std::vector<State<D>*> companions() { return {}; }
  /// Extra thermo.csv columns, and their values at a thermo row.
  virtual std::vector<std::string> columns() const { return {}; }
  virtual void values(System<D>&, const State<D>&, double /*t*/, std::vector<double>& /*out*/) {}
  /// Per-particle arrays for a frame at time t.
  virtual std::vector<ParticleArray> particle_arrays(System<D>&, const State<D>&, double /*t*/) { return {}; }
  /// Scalars for run.json, at the end.
  virtual std::vector<std::pair<std::string, double>> results() const { return {}; }
  virtual std::vector<Table> tables() const { return {}; }
  /// Checkpoints: whatever the diagnostic has accumulated (nothing for one that only measures).
  virtual void save(ArchiveWriter&) const {}
  virtual void load(ArchiveReader&, const State<D>& /*y*/) {}
};

}  // namespace spam
