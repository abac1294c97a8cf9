#pragma once
// The registries that turn case-file tables into model pieces.
#include <memory>
#include <numeric>
#include <string>
#include <vector>

#include "spam/core/diagnostic.hpp"
#include "spam/core/integrator.hpp"
#include "spam/core/registry.hpp"
#include "spam/core/step_operation.hpp"

namespace spam {

/// What a factory may consult while building: the particles (for group names), the box, the
/// lattice sites the particles were created on (before any initial displacement) and the
/// lattice's bonds.
template <int D>
struct Scene {
  const Particles& particles;
  const Box<D>& box;
  const Columns<D>& sites;
  const std::vector<std::array<std::size_t, 2>>& bonds;
  double mass;  ///< the first particle set's mass
  /// Particle i's mass: `mass`, or its own where the sets' masses differ (Particles::mass).
  double mass_of(std::size_t i) const { return particles.mass.empty() ? mass : particles.mass[i]; }
  double total_mass() const {
    return particles.mass.empty() ? mass * double(particles.size()) : std::accumulate(particles.mass.begin(), particles.mass.end(), 0.0);
  }
};

template <int D>
using TermRegistry = Registry<std::unique_ptr<Term<D>>, const Scene<D>&>;
template <int D>
using OperationRegistry = Registry<std::unique_ptr<StepOperation<D>>, const Scene<D>&>;
template <int D>
using IntegratorRegistry = Registry<std::unique_ptr<Integrator<D>>>;
template <int D>
using DiagnosticRegistry = Registry<std::unique_ptr<Diagnostic<D>>, const Scene<D>&>;

/// Reads `key` (a group name or a list of them, "all" for every particle) as a selector.
template <int D>
GroupSelector select_groups(const ConfigTable& t, const Scene<D>& s, std::string_view key = "groups") {
  const std::vector<std::string> names = t.strings(key);
  for (const auto& n : names) {
    if (n == "all") continue;
    bool found = false;
    for (const auto& g : s.particles.group_names) found = found || g == n;
    if (!found) {
      std::string list = "all";
      for (const auto& g : s.particles.group_names) list += ", " + g;
      t.fail(key, "no group named \"" + n + "\"; this scene has " + list);
    }
  }
  GroupSelector selector(s.particles, names);
  std::size_t members = 0;
  for (const auto g : s.particles.group) members += selector(g);
  if (members == 0) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "\"" : ", \"") + n + "\"";
    t.fail(key, "the groups " + list + " hold no particles in this scene");
  }
  return selector;
}

}  // namespace spam
