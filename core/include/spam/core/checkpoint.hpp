#pragma once
// Checkpoints of a simulation: everything that decides the steps to come, so that a run restored
// from one continues bit for bit as the original would have. That is the state vector y in the
// particles' current order, their ids and groups, time and step, where the run stands in its
// stages, the neighbour list's reference positions and counters (the list, and hence the order
// in which forces are summed, is rebuilt exactly), the integrator's history (Gear's Nordsieck
// vectors, Verlet's accelerations) and each diagnostic's accumulators.
//
// restore() is given a simulation freshly built from the same case, and checks the checkpoint
// against it: dimension, stages, particle ids, groups, state layout, integrator, diagnostics.
#include <cmath>
#include <string>
#include <unordered_map>
#include <vector>

#include <fmt/format.h>

#include "spam/core/archive.hpp"
#include "spam/core/run.hpp"

namespace spam {

template <int D>
void save(const Simulation<D>& sim, const ResumePoint& at, ArchiveWriter& w) {
  w.section("run");
  w.u64(D);
  w.u64(sim.stages.size());
  w.u64(at.stage);
  w.u64(at.done);
  for (const double v : {at.stage_start, at.start_total, at.start_kinetic}) w.f64(v);
  w.u64(sim.step);
  w.f64(sim.time);
  w.f64(sim.next_dt);

  w.section("particles");
  w.array(sim.system.particles().id);
  w.array(sim.system.particles().group);

  w.section("state");
  const StateLayout& layout = sim.state.layout();
  for (const auto* names : {&layout.fields, &layout.globals}) {
    w.u64(names->size());
    for (const auto& n : *names) w.str(n);
  }
  w.array(sim.state.data());

  sim.system.save(w);
  w.section(sim.integrator->name());
  sim.integrator->save(w);
  for (const auto& [stage, m] : sim.stage_methods) {  // none unless the case has a minimize stage
    w.section(m->name());
    m->save(w);
  }
  w.u64(sim.diagnostics.size());
  for (const auto& d : sim.diagnostics) {
    w.section(d->name());
    d->save(w);
  }
  for (const auto& o : sim.operations) o.op->save(w);
}

/// Restores a checkpoint written by save() into `sim`, built from the same case and not yet run;
/// returns where to go on from. Throws CheckpointError if the checkpoint does not fit the case.
template <int D>
ResumePoint restore(Simulation<D>& sim, ArchiveReader& r) {
  r.section("run");
  if (const auto d = r.u64("dimension"); d != std::uint64_t(D)) r.fail("written for dimension " + std::to_string(d));
  if (r.u64("stage count") != sim.stages.size()) r.fail("the case has a different number of stages");
  ResumePoint at;
  at.stage = r.u64("stage");
  at.done = r.u64("steps done in the stage");
  // (An adaptive stage's steps are the flow's: its position is its time.)
  if (at.stage >= sim.stages.size() || (!sim.adaptive && at.done > sim.stages[at.stage].steps)) r.fail("stage position outside the case's stages");
  at.stage_start = r.f64("stage start time");
  at.start_total = r.f64("initial total energy");
  at.start_kinetic = r.f64("initial kinetic energy");
  sim.step = r.u64("step");
  sim.time = r.f64("time");
  sim.next_dt = r.f64("adaptive time step");
  if (!std::isfinite(sim.time) || !std::isfinite(at.stage_start) || (!sim.adaptive && sim.step > sim.total_steps())) r.fail("time or step out of range");
  if (sim.adaptive && !(sim.next_dt > 0.0 && sim.next_dt <= sim.stages[at.stage].dt)) r.fail("adaptive time step out of range");

  r.section("particles");
  const std::size_t n = sim.state.particles();
  const auto ids = r.array<std::int64_t>("particle ids");
  if (ids.size() != n)
    r.fail(fmt::format("the checkpoint holds {} particles, the case {}: a run that rezoned (split or merged particles) cannot be restarted", ids.size(), n));
  const auto groups = r.array<std::uint8_t>("particle groups", n);
  std::unordered_map<std::int64_t, std::size_t> where;
  const auto& built = sim.system.particles().id;
  for (std::size_t i = 0; i < n; ++i) where.emplace(built[i], i);
  std::vector<std::size_t> perm(n);
  std::vector<bool> used(n, false);
  for (std::size_t k = 0; k < n; ++k) {
    const auto it = where.find(ids[k]);
    if (it == where.end() || used[it->second]) r.fail("particle ids are not those of the case");
    perm[k] = it->second;
    used[it->second] = true;
  }
  sim.system.reorder(perm);
  if (sim.system.particles().group != groups) r.fail("particle groups are not those of the case");

  r.section("state");
  StateLayout layout;
  for (auto* names : {&layout.fields, &layout.globals}) {
    names->resize(r.count("state variable names", 8));
    for (auto& name : *names) name = r.str("state variable name");
  }
  if (!(layout == sim.state.layout())) r.fail("the state variables differ from the case's");
  const auto y = r.array<double>("state vector", sim.state.data().size());
  if (!std::all_of(y.begin(), y.end(), [](double v) { return std::isfinite(v); })) r.fail("the state vector is not finite");
  std::copy(y.begin(), y.end(), sim.state.data().begin());

  detail::enter(sim, sim.stages[at.stage]);
  sim.system.load(r);
  r.section(sim.integrator->name());
  sim.integrator->load(r, sim.state);
  for (auto& [stage, m] : sim.stage_methods) {
    r.section(m->name());
    m->load(r, sim.state);
  }
  if (r.u64("diagnostic count") != sim.diagnostics.size()) r.fail("the case has a different number of diagnostics");
  for (auto& d : sim.diagnostics) {
    r.section(d->name());
    d->load(r, sim.state);
  }
  for (auto& o : sim.operations) o.op->load(r);
  return at;
}

}  // namespace spam
