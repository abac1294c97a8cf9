#pragma once
// Entropy of the free expansion (Sec. V, Eq. 23, Fig. 7). The Lucy fluid is a two-dimensional
// ideal gas (P = rho^2/2, gamma = 2): its thermal energy per particle e is the potential share
// (1/2) sum_j phi_ij plus the kinetic energy of the motion relative to the local flow,
// 2 kT / m = <v^2> - <v>^2 (Eq. 23). The ideal-gas entropy per particle is then
// S / Nk = ln(V T) = ln(e / rho) + const. Three estimates, written as their change since t = 0:
//   entropy_particle  smooth-particle averages at each particle (Eq. 22 with the Lucy weight):
//                     rho_i, the flow v_i = (sum_j w_ij v_j) / rho_i and the thermal energy
//                     relative to it; S = mean_i ln(e_i / n_i), with the number density
//                     n_i = sum_{j != i} w_ij of the other particles (the self term w(0) of
//                     rho_i would bias the volume ratio: ln(4.18 / 1.18) instead of ln 4 at h = 3);
//   entropy_cell      the same from fields interpolated on a grid: S = sum_c rho_c ln(e_c / rho_c)
//                     / sum_c rho_c;
//   entropy_lab       as entropy_particle but with the laboratory-frame kinetic energy, which
//                     wrongly counts the flow as heat and rises already during the adiabatic
//                     expansion.
// A free expansion from rest at rho = 4 to rho = 1 conserves the energy per particle, so once
// the flow has thermalised Delta S / Nk = ln 4. Particles (and cells) without thermal energy,
// such as isolated particles streaming ahead of the front, have no local temperature and are
// left out of the averages.
#include <array>
#include <cmath>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "spam/core/diagnostic.hpp"
#include "spam/core/parallel.hpp"
#include "spam/md/pair_potentials.hpp"
#include "spam/sph/grid.hpp"

namespace spam::md {

template <int D>
class ExpansionEntropy final : public Diagnostic<D> {
 public:
  ExpansionEntropy(double h, std::array<std::size_t, D> cells) : w_(h), potential_(h), cells_(cells) {}
  std::string_view name() const override { return "expansion_entropy"; }
  std::vector<std::string> columns() const override { return {"entropy_particle", "entropy_cell", "entropy_lab"}; }

  void values(System<D>& s, const State<D>& y, double, std::vector<double>& out) override {
    const std::array<double, 3> now = entropies(s, y);
    if (!have_start_) {
      start_ = now;
      have_start_ = true;
    }
    for (std::size_t k = 0; k < 3; ++k) out.push_back(now[k] - start_[k]);
  }

  void save(ArchiveWriter& w) const override {
    w.boolean(have_start_);
    w.array(std::span<const double>(start_));
  }
  void load(ArchiveReader& r, const State<D>&) override {
    have_start_ = r.boolean("entropy origin");
    const std::vector<double> s = r.array<double>("entropy origin", 3);
    std::copy(s.begin(), s.end(), start_.begin());
  }

  /// [particle, cell, lab] entropies per particle (not differences).
  std::array<double, 3> entropies(System<D>& s, const State<D>& y) const {
    const std::size_t n = y.particles();
    const NeighbourList<D>& nl = *s.neighbours_for(y);
    const auto x = y.x();
    const auto v = y.v();
    const double m = s.mass(), w0 = m * w_.value(0.0);
    // Pass 1, on the threads: density, flow momentum, lab kinetic energy density and potential
    // share per particle, in one block [rho | ek | u | p (D a particle)], each starting from the
    // particle's own (self) term. scatter_add balances the threads by the list's pairs and adds
    // their copies in a fixed order: bitwise repeatable for a thread count.
    std::vector<double> sums(std::size_t(3 + D) * n, 0.0);
    const std::span<const double> rho(sums.data(), n), ek(sums.data() + n, n), u(sums.data() + 2 * n, n);
    const auto p = [&](std::size_t i) { return Eigen::Map<const Vec<D>>(sums.data() + 3 * n + D * i); };
    for (std::size_t i = 0; i < n; ++i) {
      sums[i] = w0;
      sums[n + i] = w0 * 0.5 * v.col(Eigen::Index(i)).squaredNorm();
      for (int a = 0; a < D; ++a) sums[3 * n + D * i + std::size_t(a)] = w0 * v(a, Eigen::Index(i));
    }
    const double h = w_.range();
    scatter_add(n, std::span<double>(sums), scratch_, [&](std::size_t begin, std::size_t end, std::span<double> out) {
      double* const rho_o = out.data();
      double* const ek_o = rho_o + n;
      double* const u_o = ek_o + n;
      double* const p_o = u_o + n;
      for (std::size_t i = begin; i < end; ++i) {
        for (const std::uint32_t j : nl.neighbours(i)) {
          const double r = s.box().minimum_image(Vec<D>(x.col(Eigen::Index(i)) - x.col(j))).norm();
          if (r >= h) continue;
          const double wij = m * w_.value(r), phi = potential_.w.value(r);
          rho_o[i] += wij, rho_o[j] += wij;
          for (int a = 0; a < D; ++a) {
            p_o[D * i + std::size_t(a)] += wij * v(a, j);
            p_o[D * j + std::size_t(a)] += wij * v(a, Eigen::Index(i));
          }
          ek_o[i] += wij * 0.5 * v.col(j).squaredNorm();
          ek_o[j] += wij * 0.5 * v.col(Eigen::Index(i)).squaredNorm();
          u_o[i] += 0.5 * phi, u_o[j] += 0.5 * phi;
        }
      }
    }, nl.row_starts());
    double sp = 0.0, sl = 0.0;
    std::size_t np = 0, nl_count = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double others = (rho[i] - w0) / m;  // number density of the other particles
      if (others <= 0.0) continue;
      const double flow = 0.5 * (p(i) / rho[i]).squaredNorm();
      const double e = u[i] + ek[i] / rho[i] - flow, e_lab = u[i] + ek[i] / rho[i];
      if (e > 0.0) sp += std::log(e / others), ++np;
      if (e_lab > 0.0) sl += std::log(e_lab / others), ++nl_count;
    }
    // Cells: interpolated density, momentum, kinetic energy and potential share.
    const auto g = sph::interpolate<D>(s.box(), sph::grid_over<D>(s.box(), cells_), w_, m, x, v, {std::vector<double>(u.begin(), u.end())});
    double sc = 0.0, mass_sum = 0.0;
    for (std::size_t c = 0; c < g.grid.points(); ++c) {
      const double r = g.density[c];
      if (r <= 1e-12) continue;
      double flow = 0.0;
      for (int a = 0; a < D; ++a) flow += 0.5 * std::pow(g.momentum[D * c + a] / r, 2);
      const double e = (g.energy[c] + g.scalars[0][c]) / r - flow;
      if (e <= 0.0) continue;
      sc += r * std::log(e / r);
      mass_sum += r;
    }
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {np ? sp / double(np) : nan, mass_sum > 0 ? sc / mass_sum : nan, nl_count ? sl / double(nl_count) : nan};
  }

 private:
  sph::Lucy<D> w_;
  LucyPotential<D> potential_;
  std::array<std::size_t, D> cells_;
  mutable ScatterScratch scratch_;  // the threads' copies of pass 1's sums
  std::array<double, 3> start_{};
  bool have_start_ = false;
};

}  // namespace spam::md
