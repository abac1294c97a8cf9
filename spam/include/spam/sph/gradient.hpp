#pragma once
// Smooth-particle gradients of per-particle fields (the paper's Sec. VIII: grad rho, grad v,
// grad T, ...), in the difference form that vanishes for a constant field:
//   (grad f)_i = sum_j m (f_j - f_i) grad_i w_ij / rho_i           (a scalar field: a vector),
//   (grad u)_i = sum_j m grad_i w_ij (u_j - u_i)^T / rho_i          (a vector field: a D x D
//                tensor, (grad u)_ab = d u_b / d x_a),
// over the shared half neighbour list, with the densities rho_i the caller has (Eq. 30a).
#include <span>
#include <vector>

#include "spam/sph/pairs.hpp"

namespace spam::sph {

template <int D, class K>
std::vector<Vec<D>> gradient(const Context<D>& c, const State<D>& y, const K& w, std::span<const double> rho, std::span<const double> f) {
  std::vector<Vec<D>> g(y.particles(), Vec<D>::Zero());
  for_pairs_within(c, y, w.range(), [&](std::size_t i, std::size_t j, const Vec<D>& r, double r2) {
    const Vec<D> d = (-c.mass * w.minus_derivative_over_r(std::sqrt(r2)) * (f[j] - f[i])) * r;  // m (f_j - f_i) grad_i w_ij
    g[i] += d;
    g[j] += d;  // m (f_i - f_j) grad_j w_ji
  });
  for (std::size_t i = 0; i < g.size(); ++i) g[i] /= rho[i];
  return g;
}

template <int D, class K>
std::vector<Eigen::Matrix<double, D, D>> gradient(const Context<D>& c, const State<D>& y, const K& w, std::span<const double> rho,
                                                  const Columns<D>& u) {
  std::vector<Eigen::Matrix<double, D, D>> g(y.particles(), Eigen::Matrix<double, D, D>::Zero());
  for_pairs_within(c, y, w.range(), [&](std::size_t i, std::size_t j, const Vec<D>& r, double r2) {
    const Vec<D> gw = -c.mass * w.minus_derivative_over_r(std::sqrt(r2)) * r;  // m grad_i w_ij
    const Eigen::Matrix<double, D, D> d = gw * (u.col(Eigen::Index(j)) - u.col(Eigen::Index(i))).transpose();
    g[i] += d;
    g[j] += d;
  });
  for (std::size_t i = 0; i < g.size(); ++i) g[i] /= rho[i];
  return g;
}

}  // namespace spam::sph
