#pragma once
// The pressure tensor of the whole system, as thermo columns (LAMMPS's compute pressure):
//   P V = sum_i m_i v_i v_i^T + W,   W = sum over pairs r_ij f_ij^T   (r_ij = x_i - x_j),
// the kinetic part in the laboratory frame, W the virial of the interparticle forces
// (Term::add_virial): pairs, bonds, the surface energy, and a continuum particle's volume times
// the stress it carries. Forces from outside the particle set (gravity, walls, tethers, the
// ball) are body forces: the local pressure tensor of Irving and Kirkwood leaves them out, so P
// is its volume average. V is the box's volume (length in 1D, area in 2D) unless the case
// gives one. The scalar pressure is trace(P) / D. Optionally each frame carries every
// particle's m v v^T + W_i (`pressure_volume`, nine components, pressure times volume).
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "spam/core/diagnostic.hpp"

namespace spam::md {

template <int D>
class PressureTensor final : public Diagnostic<D> {
 public:
  using Matrix = Eigen::Matrix<double, D, D>;

  PressureTensor(const System<D>& s, double volume, bool per_particle) : volume_(volume), per_particle_(per_particle) {
    if (const std::string t = s.term_without_virial(); !t.empty())
      throw std::invalid_argument("the pressure needs the virial of every interparticle force, and term " + t +
                                  " has none in this model (the pair forms of viscosity, artificial viscosity and artificial stress)");
  }
  std::string_view name() const override { return "pressure"; }
  // (A pair's half on a ghost goes back to its owner: particle_arrays.)
  bool distributed() const override { return true; }

  std::vector<std::string> columns() const override {
    std::vector<std::string> c{"pressure"};
    for (const auto& [a, b] : components()) c.push_back(fmt::format("P_{}{}", "xyz"[a], "xyz"[b]));
    return c;
  }

  void values(System<D>& s, const State<D>& y, double t, std::vector<double>& out) override {
    const Matrix p = tensor(s, y, t, {}) / volume_;
    out.push_back(p.trace() / D);
    for (const auto& [a, b] : components()) out.push_back(p(a, b));
  }

  std::vector<ParticleArray> particle_arrays(System<D>& s, const State<D>& y, double t) override {
    if (!per_particle_) return {};
    std::vector<double> w(D * D * y.particles(), 0.0);
    tensor(s, y, t, w);
    s.add_ghosts_to_owners(w, D * D);  // a pair across a face, listed on one rank, gives half to a ghost
    ParticleArray a{"pressure_volume", 9, std::vector<double>(9 * y.particles(), 0.0)};
    for (std::size_t i = 0; i < y.particles(); ++i)
      for (int r = 0; r < D; ++r)
        for (int c = 0; c < D; ++c) a.values[9 * i + std::size_t(3 * r + c)] = w[D * D * i + std::size_t(r + D * c)];
    return {std::move(a)};
  }

  /// Kinetic part plus virial, sum_i m_i v_i v_i^T + W (pressure times volume); with
  /// `per_particle` of D x D entries a particle, each particle's share too.
  static Matrix tensor(System<D>& s, const State<D>& y, double t, std::span<double> per_particle) {
    Virial<D> w;
    w.per_particle = per_particle;
    s.virial(t, y, w);
    const auto v = y.v();
    const std::size_t n = s.owned(y);
    if (per_particle.empty()) {
      // The total alone, in a plain loop (through Virial::add_particle it was an eighth of a 2D
      // run with a row every step).
      Matrix k = Matrix::Zero();
      for (std::size_t i = 0; i < n; ++i) {
        const Vec<D> vi = v.col(Eigen::Index(i));
        k.noalias() += (s.mass(i) * vi) * vi.transpose();
      }
      w.total += k;
    } else {
      for (std::size_t i = 0; i < n; ++i) {
        const Vec<D> vi = v.col(Eigen::Index(i));
        w.add_particle(i, s.mass(i) * vi * vi.transpose());
      }
    }
    s.sum_over_ranks(std::span<double>(w.total.data(), D * D));  // each pair's share is on one rank alone
    return w.total;
  }

 private:
  // The independent components in LAMMPS's order: xx, yy, zz, xy, xz, yz.
  static std::vector<std::pair<int, int>> components() {
    std::vector<std::pair<int, int>> c;
    for (int a = 0; a < D; ++a) c.emplace_back(a, a);
    for (int a = 0; a < D; ++a)
      for (int b = a + 1; b < D; ++b) c.emplace_back(a, b);
    return c;
  }

  double volume_;
  bool per_particle_;
};

}  // namespace spam::md
