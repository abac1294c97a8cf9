#pragma once
// The artificial terms as a pair sees them (the laws and their parameters are in
// materials/transport.hpp): Monaghan's artificial viscosity Pi_ij of an approaching pair, Price's
// artificial conductivity, and Monaghan's artificial stress R_i that tension switches on against
// the tensile instability.
#include <cmath>
#include <optional>

#include <Eigen/Eigenvalues>

#include "spam/core/vec.hpp"
#include "spam/materials/transport.hpp"

namespace spam::sph {

/// Monaghan's Pi_ij for a pair at separation r = x_i - x_j with v_ij = v_i - v_j, squared sound
/// speeds c2 and densities rho, kernel range h: (-alpha c_ij mu + beta mu^2) / rho_ij for an
/// approaching pair (v_ij . r < 0), mu = h v_ij . r / (r^2 + eps h^2), else 0.
template <int D>
[[gnu::always_inline]] inline double monaghan_viscosity(const materials::ArtificialViscosity& av, double c2i, double c2j, double rhoi, double rhoj, const Vec<D>& r,
                          const Vec<D>& vij, double h) {
  const double vr = vij.dot(r);
  if (vr >= 0.0) return 0.0;
  const double mu = h * vr / (r.squaredNorm() + av.epsilon * h * h);
  const double cij = 0.5 * (std::sqrt(c2i) + std::sqrt(c2j)), rhoij = 0.5 * (rhoi + rhoj);
  return (-av.alpha * cij * mu + av.beta * mu * mu) / rhoij;
}

/// Price's artificial conductivity for a pair: the heat per unit mass of the partner that i gets,
/// alpha v_u (e_i - e_o) / rho_io e_io . grad_i w with v_u = sqrt(|P_i - P_o| / rho_io), rho_io
/// the pair's mean density; e_io . grad_i w = -f |r| for grad_i w = -f r (f >= 0).
inline double artificial_conduction(const materials::ArtificialConductivity& ac, double ei, double eo, double pi, double po, double rhoi,
                                    double rhoo, double r, double f) {
  const double rho = 0.5 * (rhoi + rhoo);
  return -ac.alpha * std::sqrt(std::abs(pi - po) / rho) * (ei - eo) / rho * f * r;
}

/// Monaghan's artificial stress R from the elastic stress over rho^2, s = (p I - S) / rho^2
/// (compression positive): for a solid, in the frame of its principal axes, -epsilon s_aa where
/// s_aa < 0 (tension), else 0 (Gray, Monaghan & Swift, Comput. Methods Appl. Mech. Eng. 190, 6641
/// (2001)); for a fluid (s = p / rho^2 I) -epsilon p / rho^2 I in tension. Zero without one.
template <int D>
Eigen::Matrix<double, D, D> artificial_tension(const std::optional<materials::ArtificialStress>& stress, bool solid,
                                               const Eigen::Matrix<double, D, D>& s) {
  using Tensor = Eigen::Matrix<double, D, D>;
  if (!stress) return Tensor::Zero();
  const double eps = stress->epsilon;
  if (!solid) return s(0, 0) < 0.0 ? Tensor(-eps * s) : Tensor::Zero();
  const Eigen::SelfAdjointEigenSolver<Tensor> eig(s);
  const Vec<D> r = (-eps * eig.eigenvalues().array()).max(0.0);
  return eig.eigenvectors() * r.asDiagonal() * eig.eigenvectors().transpose();
}

}  // namespace spam::sph
