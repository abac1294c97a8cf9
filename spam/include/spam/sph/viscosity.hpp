#pragma once
// Newtonian viscosity (materials::Viscosity: shear eta, bulk zeta) in SPAM, in the tensor form:
// the velocity gradient at every particle from its real and image neighbours,
//   (grad v)_i = sum_j m_j (v_j - v_i) grad_i w_ij / rho_i   (d v_b / d x_a at (a, b)),
// and the viscous stress it gives, which the motion equation (Eq. 32b) takes with the pressure:
//   P_i = p_i I - eta (grad v + grad v^T - (2/D) div v I) - zeta div v I.
// It carries the full stress tensor (the paper's scenes, and a solid's Jaumann rate reads the
// same gradient), but as the divergence of a gradient it leaves the odd-even mode of a shear flow
// undamped.
#include <span>
#include <vector>

#include "spam/core/parallel.hpp"
#include "spam/materials/transport.hpp"
#include "spam/sph/mirrors.hpp"
#include "spam/sph/pairs.hpp"

namespace spam::sph {

/// (grad v)_i at every particle into G (zeroed first), with the images of `walls`.
template <int D, class K>
void velocity_gradients(const K& w, const std::vector<MirrorWall<D>>& walls, const Context<D>& c, const State<D>& y, const std::vector<double>& rho,
                        std::vector<Eigen::Matrix<double, D, D>>& G, ScatterScratch& scratch) {
  using Tensor = Eigen::Matrix<double, D, D>;
  static_assert(sizeof(Tensor) == D * D * sizeof(double), "tensors are scattered as plain arrays of doubles");
  const std::size_t n = y.particles();
  const auto mass = masses(c);
  const auto v = y.v();
  G.assign(n, Tensor::Zero());
  scatter_add(n, std::span<double>(reinterpret_cast<double*>(G.data()), n * D * D), scratch, [&](std::size_t begin, std::size_t end, std::span<double> out) {
    const auto Gi = [&](std::size_t i) { return Eigen::Map<Tensor>(out.data() + D * D * i); };
    for_kernel_pairs(w, c, y, begin, end, [&](std::size_t i, std::size_t j, const Vec<D>& r, double f) {
      const Vec<D> g = -f * r;  // grad_i w_ij; grad_j w_ji = -g
      const Vec<D> dv = v.col(Eigen::Index(j)) - v.col(Eigen::Index(i));
      Gi(i) += mass(j) * g * dv.transpose();
      Gi(j) += mass(i) * g * dv.transpose();  // (v_i - v_j) grad_j w_ji
    });
    for_images(w, walls, c, y, begin, end, [&](std::size_t i, std::size_t j, const MirrorWall<D>& wall, const Vec<D>& r, double f) {
      const Vec<D> g = -f * r;
      Gi(i) += mass(j) * g * (wall.image_velocity(v.col(Eigen::Index(j))) - v.col(Eigen::Index(i))).transpose();
    });
  }, c.neighbours->row_starts(), D * D);
  parallel_for(n, [&](std::size_t i) { G[i] /= rho[i]; });
}

/// The stress over rho^2 from its elastic part and the velocity gradient G: elastic - (eta (G +
/// G^T - (2/D) tr G I) + zeta tr G I) / rho^2.
template <int D>
Eigen::Matrix<double, D, D> with_viscous_stress(const materials::Viscosity& viscosity, const Eigen::Matrix<double, D, D>& elastic, double rho,
                                                const Eigen::Matrix<double, D, D>& G) {
  using Tensor = Eigen::Matrix<double, D, D>;
  const double div = G.trace();
  const Tensor shear = G + G.transpose() - (2.0 / D) * div * Tensor::Identity();
  return elastic - (viscosity.shear * shear + viscosity.bulk * div * Tensor::Identity()) / (rho * rho);
}

}  // namespace spam::sph
