#pragma once
// The elastic-plastic solid (materials/solid.hpp) as SPAM particles carry it: the deviatoric
// stress S_i as D (D + 1) / 2 state fields with the Jaumann rate from (grad v)_i, returned to the
// yield surface after every step, where failure is also decided; and the per-unit-mass fields of
// its energy accounting (plastic strain and work, failure energy, damage, heat).
#include <array>
#include <string>
#include <utility>
#include <vector>

#include "spam/core/parallel.hpp"
#include "spam/core/state.hpp"
#include "spam/materials/eos.hpp"
#include "spam/materials/solid.hpp"

namespace spam::sph {

template <int D>
class SolidFields {
 public:
  using Tensor = Eigen::Matrix<double, D, D>;

  /// The state fields, in order: stress_ab (a <= b), plastic_strain, plastic_work,
  /// failure_energy, damage, heat.
  static std::vector<std::string> names() {
    std::vector<std::string> out;
    for (const auto& [a, b] : components()) out.push_back(std::string("stress_") + "xyz"[a] + "xyz"[b]);
    for (const char* f : {"plastic_strain", "plastic_work", "failure_energy", "damage", "heat"}) out.push_back(f);
    return out;
  }
  void bind(const State<D>& y) {
    for (std::size_t k = 0; k < components().size(); ++k) {
      const auto [a, b] = components()[k];
      stress_[k] = y.field_index(std::string("stress_") + "xyz"[a] + "xyz"[b]);
    }
    plastic_strain_ = y.field_index("plastic_strain");
    plastic_work_ = y.field_index("plastic_work");
    failure_ = y.field_index("failure_energy");
    damage_ = y.field_index("damage");
    heat_ = y.field_index("heat");
  }
  /// The field that takes up the work of the artificial terms and what rezoning's merges dissipate.
  std::size_t heat() const { return heat_; }

  Tensor deviator(const State<D>& y, std::size_t i) const {
    Tensor S = Tensor::Zero();
    for (std::size_t k = 0; k < components().size(); ++k) {
      const auto [a, b] = components()[k];
      S(a, b) = S(b, a) = y.field(stress_[k])[i];
    }
    return S;
  }
  void set_deviator(State<D>& y, std::size_t i, const Tensor& S) const {
    for (std::size_t k = 0; k < components().size(); ++k) {
      const auto [a, b] = components()[k];
      y.field(stress_[k])[i] = S(a, b);
    }
  }
  bool damaged(const State<D>& y, std::size_t i) const { return y.field(damage_)[i] > 0.0; }
  /// The mass of the particles [0, owned) that has failed, and their whole mass.
  template <class Mass>
  std::pair<double, double> damaged_mass(const State<D>& y, std::size_t owned, Mass&& mass) const {
    const auto damage = y.field(damage_);
    double damaged = 0.0, total = 0.0;
    for (std::size_t i = 0; i < owned; ++i) {
      total += mass(i);
      if (damage[i] > 0.0) damaged += mass(i);
    }
    return {damaged, total};
  }

  /// The Jaumann rate of S into dydt from L = (grad v)^T (G holds d v_b / d x_a at (a, b)), by
  /// each particle's solid model `solid_at(i)` (null: a liquid, which keeps S = 0); a damaged
  /// particle keeps S = 0. Only the own particles [0, owned) get rates (a ghost's are its owner's).
  template <class SolidAt>
  void add_rates(SolidAt&& solid_at, const State<D>& y, const std::vector<Tensor>& G, std::size_t owned, State<D>& dydt) const {
    const auto damage = y.field(damage_);
    parallel_for(owned, [&](std::size_t i) {
      const materials::ElasticPlastic* solid = solid_at(i);
      if (!solid || damage[i] > 0.0) return;
      const Tensor rate = materials::jaumann_rate<D>(*solid, deviator(y, i), G[i].transpose());
      for (std::size_t k = 0; k < components().size(); ++k) {
        const auto [a, b] = components()[k];
        dydt.field(stress_[k])[i] = rate(a, b);
      }
    });
  }

  /// The radial return onto the yield surface, then the failure test, after a step at densities
  /// rho: the shear energy the return removes is added to plastic_work, the energy a failing
  /// particle releases to failure_energy (both per unit mass); `failed_energy(i, rho)` is the
  /// volumetric energy per unit mass of a damaged particle. `solid_at(i)` and `eos_at(i)` are
  /// particle i's models (a null solid: a liquid, left alone).
  template <class SolidAt, class EosAt, class FailedEnergy>
  void return_to_yield(SolidAt&& solid_at, EosAt&& eos_at, const std::vector<double>& rho, FailedEnergy&& failed_energy, State<D>& y) const {
    auto eps_p = y.field(plastic_strain_), work = y.field(plastic_work_);
    auto released = y.field(failure_), damage = y.field(damage_);
    parallel_for(y.particles(), [&](std::size_t i) {
      const materials::ElasticPlastic* solid = solid_at(i);
      if (!solid || damage[i] > 0.0) return;
      const materials::EquationOfState& eos = eos_at(i);
      Tensor S = deviator(std::as_const(y), i);
      work[i] += materials::radial_return<D>(*solid, S, eps_p[i]) / rho[i];
      const double p = eos.pressure(rho[i], 0.0);
      if (solid->failure && materials::fails<D>(*solid->failure, p, S, eps_p[i], work[i])) {
        damage[i] = 1.0;
        released[i] += materials::shear_energy_density<D>(*solid, S) / rho[i] + eos.energy(rho[i]) - failed_energy(i, rho[i]);
        S.setZero();
      }
      set_deviator(y, i, S);
    });
  }

  /// The solid's energy accounting (see Fluid::observables).
  struct Energies {
    double volumetric = 0.0, shear = 0.0, plastic = 0.0, failure = 0.0, heat = 0.0;
  };
  template <class SolidAt, class Mass, class Volumetric>
  Energies energies(SolidAt&& solid_at, const State<D>& y, const std::vector<double>& rho, std::size_t owned, Mass&& mass,
                    Volumetric&& volumetric) const {
    Energies s;
    const auto work = y.field(plastic_work_), released = y.field(failure_);
    for (std::size_t i = 0; i < owned; ++i) {
      s.volumetric += mass(i) * volumetric(i, rho[i]);
      if (const materials::ElasticPlastic* solid = solid_at(i)) s.shear += mass(i) * materials::shear_energy_density<D>(*solid, deviator(y, i)) / rho[i];
      s.plastic += mass(i) * work[i];
      s.failure += mass(i) * released[i];
      s.heat += mass(i) * y.field(heat_)[i];
    }
    return s;
  }

 private:
  // The deviatoric stress components (a <= b), in the order of the state fields.
  static constexpr std::array<std::pair<int, int>, D*(D + 1) / 2> components() {
    std::array<std::pair<int, int>, D*(D + 1) / 2> c{};
    std::size_t k = 0;
    for (int a = 0; a < D; ++a)
      for (int b = a; b < D; ++b) c[k++] = {a, b};
    return c;
  }

  std::array<std::size_t, D*(D + 1) / 2> stress_{};
  std::size_t plastic_strain_ = 0, plastic_work_ = 0, failure_ = 0, damage_ = 0, heat_ = 0;
};

}  // namespace spam::sph
