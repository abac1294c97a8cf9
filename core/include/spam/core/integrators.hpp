#pragma once
// The integrator registry: `integrator.type` in case.toml.
#include <memory>

#include "spam/core/gear.hpp"
#include "spam/core/leapfrog.hpp"
#include "spam/core/rk4.hpp"
#include "spam/core/term_registry.hpp"
#include "spam/core/verlet.hpp"

namespace spam {

template <int D>
IntegratorRegistry<D> integrator_registry() {
  IntegratorRegistry<D> r;
  r.add("rk4", [](const ConfigTable&) -> std::unique_ptr<Integrator<D>> { return std::make_unique<RungeKutta4<D>>(); });
  r.add("gear", [](const ConfigTable&) -> std::unique_ptr<Integrator<D>> { return std::make_unique<Gear5<D>>(); });
  r.add("leapfrog", [](const ConfigTable&) -> std::unique_ptr<Integrator<D>> { return std::make_unique<Leapfrog<D>>(); });
  r.add("verlet", [](const ConfigTable&) -> std::unique_ptr<Integrator<D>> { return std::make_unique<VelocityVerlet<D>>(); });
  return r;
}

}  // namespace spam
