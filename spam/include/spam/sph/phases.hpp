#pragma once
// Several materials in one SPAM term: groups of particles may each be a material of their own (an
// equation of state, a start density and, for a solid, its deviatoric model; [[terms.materials]]),
// the term's own being material 0.
// With more than one material the pair terms take the forms that see no interface in a uniform
// pressure (Colagrossi & Landrini, J. Comput. Phys. 191, 448 (2003)):
//   motion      dv_i/dt = -sum_j m_j (P_i + P_j) / (rho_i rho_j) . grad_i w_ij,
//   continuity  drho_i/dt = rho_i sum_j (m_j / rho_j) v_ij . grad_i w_ij.
// The one-material forms, -sum_j m_j (P_i / rho_i^2 + P_j / rho_j^2) and sum_j m_j v_ij, weigh
// each neighbour by its mass: across an interface at rest at pressure p a particle of the light
// liquid then feels p / rho_i^2 sum_j m_j grad_i w_ij, which the mass jump leaves unbalanced (of
// order p / (rho h) against gravity's g, several g at the interface of a tank), and its density
// grows as if its heavy neighbours' mass were its own. The forms above weigh by the volume
// m_j / rho_j, whose sum has no jump. Both conserve momentum pair by pair, and in time the
// energy sum_i m_i e_i(rho_i) + K: the pair's work on the two densities,
// m_i m_j (P_i + P_j) / (rho_i rho_j) v_ij . grad w, is what its force takes from their motion.
// Density diffusion (diffusion.hpp) acts between particles of one material only: across the
// interface it would carry the heavy liquid's density into the light one. A wall particle
// (boundary.hpp) takes its density from its own group's material. A material may be an
// elastic-plastic solid (solid.hpp): its particles carry the deviatoric stress, the others keep
// S = 0, and the pair terms above carry the solid's whole stress P - S to the liquid beside it.
// Its strain rate is the velocity gradient's volume form, sum_j (m_j / rho_j) (v_j - v_i) grad_i
// w_ij (viscosity.hpp), the continuity's partner: weighed by mass, a light neighbour counts half
// and the solid's top row integrates a strain rate its density does not follow. No density
// diffusion acts in a solid: it would move the density off the strain.
#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

#include "spam/core/term.hpp"
#include "spam/materials/eos.hpp"
#include "spam/materials/solid.hpp"

namespace spam::sph {

/// A material of its own for some groups: its equation of state, the continuity density its
/// particles start from (default the equation of state's rest density), and for an elastic-plastic
/// solid its deviatoric model.
struct Material {
  materials::EquationOfState eos{materials::Polytrope{}};
  std::optional<double> start_density;
  std::optional<materials::ElasticPlastic> solid;
};

/// Each particle's material, from its group: the term's own (0) or one of the case's materials.
class Phases {
 public:
  Phases() = default;
  /// `own` the term's material, `others` the case's, `of_group[g]` the material of group g (0
  /// where the term's own; empty where there are no others).
  Phases(const Material& own, const std::vector<Material>& others, std::vector<std::uint8_t> of_group) : of_group_(std::move(of_group)) {
    materials_.push_back(own);
    materials_.insert(materials_.end(), others.begin(), others.end());
    for (const Material& m : materials_) c0_.push_back(std::sqrt(m.eos.sound_speed2(m.eos.zero_pressure_density(), 0.0)));
  }

  /// Whether there is more than the term's own material.
  bool several() const { return materials_.size() > 1; }
  std::size_t count() const { return materials_.size(); }
  /// Each particle's material from its group (the context's particles, ghosts included), before
  /// the per-particle queries below.
  template <int D>
  void assign(const Context<D>& c) const {
    if (!several()) return;
    at_.resize(c.particles.size());
    for (std::size_t i = 0; i < at_.size(); ++i) at_[i] = of_group_[c.particles.group[i]];
  }
  std::size_t material(std::size_t i) const { return several() ? at_[i] : 0; }
  const materials::EquationOfState& eos(std::size_t i) const { return materials_[material(i)].eos; }
  /// The continuity density that i starts from: its material's start density, else its rest density.
  double start_density(std::size_t i) const {
    const Material& m = materials_[material(i)];
    return m.start_density.value_or(m.eos.zero_pressure_density());
  }
  /// The rest sound speed of i's material (density diffusion).
  double c0(std::size_t i) const { return c0_[material(i)]; }
  bool same(std::size_t i, std::size_t j) const { return !several() || at_[i] == at_[j]; }
  /// Each particle's material as assigned (several materials), and each material's rest sound
  /// speed (the term's own first): for the liquid's vector path (liquid.hpp).
  const std::uint8_t* materials_of_particles() const { return at_.data(); }
  const double* rest_sound_speeds() const { return c0_.data(); }
  /// i's solid model, or null where i is a liquid.
  const materials::ElasticPlastic* solid(std::size_t i) const {
    const auto& s = materials_[material(i)].solid;
    return s ? &*s : nullptr;
  }
  /// Whether density diffusion acts between i and j: two particles of one liquid.
  bool diffuse(std::size_t i, std::size_t j) const { return same(i, j) && !solid(i); }
  /// Whether any material is a solid (the term then carries the solid's fields).
  bool any_solid() const {
    for (const Material& m : materials_)
      if (m.solid) return true;
    return false;
  }

 private:
  std::vector<Material> materials_;
  std::vector<double> c0_;
  std::vector<std::uint8_t> of_group_;
  mutable std::vector<std::uint8_t> at_;
};

}  // namespace spam::sph
