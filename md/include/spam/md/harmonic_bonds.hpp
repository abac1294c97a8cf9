#pragma once
// Harmonic springs between bonded pairs (the paper's Eq. 8):
//   phi = kappa/2 s^2,   F_i = kappa s r_ij/|r_ij|,   r_ij = x_j - x_i,
// with the stretch s = |r_ij| - d in 2 and 3 D. In 1 D the stretch is signed, s = x_j - x_i - d
// for a bond (i, j) oriented along the chain, so that the force is Eq. 8's linear
// kappa (x_{i+1} - x_i - d) even when strong compression makes neighbours cross (a chain thrown
// at a wall): |x_ij| would put a cusp into the potential there. The separation is the minimum
// image, so that a bond may cross a periodic boundary (the periodic chain of Eq. 10).
// Units: the paper's reduced units (m = kappa = d = 1).
#include <array>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "spam/core/term.hpp"

namespace spam::md {

template <int D>
class HarmonicBonds final : public Term<D> {
 public:
  using Bond = std::array<std::size_t, 2>;  // particle indices (kept current across re-sorting)

  HarmonicBonds(std::vector<Bond> bonds, double stiffness, double length)
      : bonds_(std::move(bonds)), kappa_(stiffness), d_(length) {}

  /// Bonds i -- i+1 along particles 0..n-1 in id order; `closed` adds the bond n-1 -- 0.
  static std::vector<Bond> chain(std::size_t n, bool closed) {
    std::vector<Bond> b;
    for (std::size_t i = 0; i + 1 < n; ++i) b.push_back({i, i + 1});
    if (closed && n > 2) b.push_back({n - 1, 0});
    return b;
  }

  std::string_view name() const override { return "harmonic_bonds"; }
  TermTraits traits() const override { return {.conservative = true, .interparticle = true}; }

  void add_rates(const Context<D>& c, const State<D>& y, State<D>& dydt) const override {
    const auto x = y.x();
    auto a = dydt.v();
    const double k_over_m = kappa_ / c.mass;
    for (const auto& [i, j] : bonds_) {
      const Vec<D> r = c.box.minimum_image(x.col(Eigen::Index(j)) - x.col(Eigen::Index(i)));
      Vec<D> f;  // acceleration of i; j gets the opposite
      if constexpr (D == 1) {
        f[0] = k_over_m * (r[0] - d_);
      } else {
        const double len = r.norm();
        f = k_over_m * (len - d_) / len * r;
      }
      a.col(Eigen::Index(i)) += f;
      a.col(Eigen::Index(j)) -= f;
    }
  }

  double potential_energy(const Context<D>& c, const State<D>& y) const override {
    const auto x = y.x();
    double u = 0.0;
    for (const auto& [i, j] : bonds_) {
      const double s = stretch(c.box.minimum_image(x.col(Eigen::Index(j)) - x.col(Eigen::Index(i))));
      u += 0.5 * kappa_ * s * s;
    }
    return u;
  }

  /// r_ji f_j^T for every bond, r_ji = x_j - x_i the minimum image and f_j the force on j.
  void add_virial(const Context<D>& c, const State<D>& y, Virial<D>& w) const override {
    const auto x = y.x();
    for (const auto& [i, j] : bonds_) {
      const Vec<D> r = c.box.minimum_image(x.col(Eigen::Index(j)) - x.col(Eigen::Index(i)));
      w.add_pair(j, i, r, force_on_second(r));
    }
  }
  bool has_virial() const override { return true; }

  /// grad_i^2 phi = phi'' + (D - 1) phi'/r = kappa [1 + (D - 1)(r - d)/r] at both ends (kappa in 1 D).
  void add_laplacian(const Context<D>& c, const State<D>& y, std::span<double> lap) const override {
    const auto x = y.x();
    for (const auto& [i, j] : bonds_) {
      const double len = c.box.minimum_image(x.col(Eigen::Index(j)) - x.col(Eigen::Index(i))).norm();
      const double l = kappa_ * (1.0 + (D - 1) * (len - d_) / len);
      lap[i] += l;
      lap[j] += l;
    }
  }

  void permute(std::span<const std::size_t> perm) override {
    std::vector<std::size_t> new_index(perm.size());
    for (std::size_t k = 0; k < perm.size(); ++k) new_index[perm[k]] = k;
    for (auto& b : bonds_) b = {new_index[b[0]], new_index[b[1]]};
  }

  const std::vector<Bond>& bonds() const { return bonds_; }
  /// The rest length d.
  double length() const { return d_; }

  /// The energy per unit time the bond b = (i, j) passes from i to j, (v_i + v_j)/2 . f_j (Lepri,
  /// Livi & Politi, Phys. Rep. 377, 1 (2003)): chain_profile's and heat_current's bond current.
  double energy_current(const Box<D>& box, const ConstColumnsMap<D>& x, const ConstColumnsMap<D>& v, const Bond& b) const {
    const auto [i, j] = b;
    const Vec<D> r = box.minimum_image(Vec<D>(x.col(Eigen::Index(j)) - x.col(Eigen::Index(i))));
    return 0.5 * (v.col(Eigen::Index(i)) + v.col(Eigen::Index(j))).dot(force_on_second(r));
  }

  /// The force the bond (i, j) exerts on j, given r_ij = x_j - x_i (minimum image); i feels minus it.
  Vec<D> force_on_second(const Vec<D>& r) const {
    if constexpr (D == 1) return Vec<D>::Constant(-kappa_ * (r[0] - d_));
    const double len = r.norm();
    return -kappa_ * (len - d_) / len * r;
  }

 private:
  double stretch(const Vec<D>& r) const {
    if constexpr (D == 1) return r[0] - d_;
    return r.norm() - d_;
  }

  std::vector<Bond> bonds_;
  double kappa_, d_;
};

}  // namespace spam::md
