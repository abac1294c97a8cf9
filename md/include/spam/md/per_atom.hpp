#pragma once
// The energies per particle, as thermo columns (LAMMPS's thermo output with thermo_modify norm
// yes, its default in Lennard-Jones units): ke_atom, pe_atom and etotal_atom, the kinetic,
// potential and total energy over the number of particles. The potential energy is evaluated
// anew (one more pass over the pairs at each thermo row).
#include <algorithm>
#include <array>
#include <string>
#include <vector>

#include "spam/core/diagnostic.hpp"

namespace spam::md {

template <int D>
class EnergyPerAtom final : public Diagnostic<D> {
 public:
  std::string_view name() const override { return "energy_per_atom"; }
  std::vector<std::string> columns() const override { return {"ke_atom", "pe_atom", "etotal_atom"}; }
  bool distributed() const override { return true; }
  void values(System<D>& s, const State<D>& y, double t, std::vector<double>& out) override {
    const double n = double(std::max<std::size_t>(1, s.total_particles(y)));
    const double k = s.kinetic_energy(y) / n, u = s.potential_energy(t, y) / n;
    out.insert(out.end(), {k, u, k + u});
  }
};

}  // namespace spam::md
