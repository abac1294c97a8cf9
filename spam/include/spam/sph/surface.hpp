#pragma once
// The phenomenological surface energy of SPAM (the paper's Eq. 44, coefficient 1/10), which
// gives a free surface the tension the bare continuum equations lack:
//   Phi_s = c sum_i |g_i|^2,   g_i = grad_i rho_i = sum_j m grad w(x_i - x_j),
// the density gradient at each particle. With H(r) = w'' r^ r^T + (w'/r)(I - r^ r^T), the
// Hessian of w, the force is
//   F_k = -dPhi_s/dx_k = -2 c m sum_j H(x_k - x_j) (g_k - g_j),
// antisymmetric pair by pair, so momentum is conserved. Two passes over the neighbour list.
#include <span>
#include <string_view>
#include <vector>

#include "spam/sph/pairs.hpp"

namespace spam::sph {

template <int D, class K>
class SurfaceEnergy final : public Term<D> {
 public:
  SurfaceEnergy(K kernel, double coefficient) : w_(kernel), c_(coefficient) {}
  std::string_view name() const override { return "surface_energy"; }
  TermTraits traits() const override { return {.conservative = true, .interparticle = true, .distributed = true}; }
  double cutoff() const override { return w_.range(); }

  void add_rates(const Context<D>& c, const State<D>& y, State<D>& dydt) const override {
    gradients(c, y, g_);
    auto a = dydt.v();
    const double k = -2.0 * c_;  // force per unit mass: -2 c m H (g_k - g_j) / m
    for_pairs(c, y, [&](std::size_t i, std::size_t j, const Vec<D>& r) {
      const Vec<D> f = k * hessian(r, g_[i] - g_[j]);
      a.col(Eigen::Index(i)) += f;
      a.col(Eigen::Index(j)) -= f;
    });
  }

  /// Each pair's force, -2 c m^2 H(r_ij) (g_i - g_j) on i, times r_ij.
  void add_virial(const Context<D>& c, const State<D>& y, Virial<D>& w) const override {
    gradients(c, y, g_);
    for_pairs(c, y, [&](std::size_t i, std::size_t j, const Vec<D>& r) {
      w.add_pair(i, j, r, Vec<D>(-2.0 * c_ * c.mass * hessian(r, g_[i] - g_[j])));
    });
  }
  bool has_virial() const override { return true; }

  double potential_energy(const Context<D>& c, const State<D>& y) const override {
    std::vector<Vec<D>> g;
    gradients(c, y, g);
    double u = 0.0;
    for (std::size_t i = 0; i < c.owned_count(); ++i) u += c_ * g[i].squaredNorm();
    return u;
  }

 private:
  // g_i = sum_j m grad w(x_i - x_j), grad w(r) = -minus_derivative_over_r(|r|) r (completed over
  // the ranks, for the force pass).
  void gradients(const Context<D>& c, const State<D>& y, std::vector<Vec<D>>& g) const {
    g.assign(y.particles(), Vec<D>::Zero());
    for_pairs(c, y, [&](std::size_t i, std::size_t j, const Vec<D>& r) {
      const Vec<D> d = -c.mass * w_.minus_derivative_over_r(r.norm()) * r;
      g[i] += d;
      g[j] -= d;
    });
    static_assert(sizeof(Vec<D>) == D * sizeof(double), "gradients are exchanged as plain arrays of doubles");
    complete_pair_sums(c, std::span<double>(reinterpret_cast<double*>(g.data()), D * g.size()), D);
    mass_ = c.mass;
  }
  // m H(r) u.
  Vec<D> hessian(const Vec<D>& r, const Vec<D>& u) const {
    const double len = r.norm();
    const Vec<D> n = r / len;
    const double along = n.dot(u), w2 = w_.second_derivative(len), w1_over_r = -w_.minus_derivative_over_r(len);
    return mass_ * (w2 * along * n + w1_over_r * (u - along * n));
  }
  // f(i, j, r = x_i - x_j) for every listed pair closer than h (and not on top of each other).
  template <class F>
  void for_pairs(const Context<D>& c, const State<D>& y, F&& f) const {
    for_pairs_within(c, y, w_.range(), [&](std::size_t i, std::size_t j, const Vec<D>& r, double r2) {
      if (r2 > 0.0) f(i, j, r);
    });
  }

  K w_;
  double c_;
  mutable double mass_ = 1.0;
  mutable std::vector<Vec<D>> g_;
};

}  // namespace spam::sph
