#pragma once
// Several pair interactions acting as one term: a mixture's Lennard-Jones pairs, one PairForce a
// pair of groups (within A, within B, between A and B, ...), each with its own coefficients, as
// LAMMPS's pair_coeff I J sets them. The coefficients of unlike pairs not given come from the
// like pairs' by a mixing rule (LAMMPS's pair_modify mix): epsilon_ij = sqrt(epsilon_i
// epsilon_j) always; sigma_ij and the cutoff by the geometric mean (`geometric`, LAMMPS's default
// for lj/cut) or the arithmetic one (`arithmetic`, Lorentz-Berthelot).
#include <algorithm>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "spam/core/term.hpp"

namespace spam::md {

template <int D>
class PairMixture final : public Term<D> {
 public:
  explicit PairMixture(std::vector<std::unique_ptr<Term<D>>> parts) : parts_(std::move(parts)) {}
  std::string_view name() const override { return "pair_mixture"; }
  TermTraits traits() const override { return {.conservative = true, .interparticle = true, .distributed = true}; }
  double cutoff() const override {
    double rc = 0.0;
    for (const auto& p : parts_) rc = std::max(rc, p->cutoff());
    return rc;
  }
  void add_rates(const Context<D>& c, const State<D>& y, State<D>& dydt) const override {
    for (const auto& p : parts_) p->add_rates(c, y, dydt);
  }
  double potential_energy(const Context<D>& c, const State<D>& y) const override {
    double u = 0.0;
    for (const auto& p : parts_) u += p->potential_energy(c, y);
    return u;
  }
  void add_virial(const Context<D>& c, const State<D>& y, Virial<D>& w) const override {
    for (const auto& p : parts_) p->add_virial(c, y, w);
  }
  bool has_virial() const override { return true; }
  /// Each part's tally (its PairForce sums them when the evaluation asks), all or none.
  bool tallied(std::uint64_t stamp, double& energy, typename Virial<D>::Matrix& virial) const override {
    energy = 0.0;
    virial.setZero();
    for (const auto& p : parts_) {
      double u = 0.0;
      typename Virial<D>::Matrix w;
      if (!p->tallied(stamp, u, w)) return false;
      energy += u;
      virial += w;
    }
    return true;
  }
  void add_laplacian(const Context<D>& c, const State<D>& y, std::span<double> lap) const override {
    for (const auto& p : parts_) p->add_laplacian(c, y, lap);
  }

 private:
  std::vector<std::unique_ptr<Term<D>>> parts_;
};

}  // namespace spam::md
