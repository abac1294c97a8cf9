#pragma once
// An elastic-plastic solid for SPAM (the paper's Sec. XI; Libersky & Petschek, in Advances in the
// Free-Lagrange Method, Springer (1991); Gray, Monaghan & Swift, Comput. Methods Appl. Mech.
// Engrg. 190, 6641 (2001)), in reduced units. The stress is sigma = -P(rho) I + S: the pressure
// from a barotropic equation of state, and a traceless deviatoric stress S evolved with the
// objective (Jaumann) rate
//
//   dS/dt = 2 G (eps - tr(eps) / D I) + S Omega^T + Omega S,
//   eps = (L + L^T) / 2,  Omega = (L - L^T) / 2,  L_ab = dv_a / dx_b,
//
// in D dimensions (the deviator is D x D and traceless, so in 2 D the plane waves travel at
// c_L^2 = (K + G) / rho and c_T^2 = G / rho, K = rho dP/drho). Plasticity is von Mises' with
// the equivalent stress sigma_eq = sqrt(3/2 S:S) and Wilkins' radial return after each step
// (Wilkins, Methods in Computational Physics 3, 211 (1964)): where sigma_eq exceeds the yield
// stress Y = Y0 + H eps_p, S is scaled back to the yield surface and the plastic strain grows by
// (sigma_eq - Y) / (3 G + H) (perfect plasticity: H = 0). The elastic shear energy per unit
// volume is S:S / (4 G); what the return removes is dissipated as heat, so the energy accounting
// kinetic + elastic + plastic dissipation + failure closes (to the integrator's error and the
// hypoelastic model's second-order mismatch).
//
// Failure: a particle whose largest principal stress (tension positive), plastic strain, or
// plastic work per unit mass passes a threshold is damaged for good: its deviatoric stress is
// released (its shear energy counted as failure energy) and it carries no tension from then on,
// P -> max(P, 0), so that its volumetric energy is e(max(rho, rho_0)) with rho_0 the zero-pressure
// density (the tensile energy it held is counted as failure energy too).
#include <algorithm>
#include <cmath>
#include <optional>

#include <Eigen/Dense>

namespace spam::materials {

/// When a particle fails.
struct Failure {
  enum class Criterion { stress, strain, energy };
  Criterion criterion = Criterion::stress;
  double threshold = 0.0;  ///< principal stress, plastic strain, or plastic work per unit mass
};

/// Shear modulus, yield and hardening of the solid, and its failure model (if any).
struct ElasticPlastic {
  double shear_modulus = 1.0;
  double yield_stress = HUGE_VAL;  ///< Y0; infinite: elastic
  double hardening = 0.0;          ///< H, the slope of yield stress against plastic strain
  std::optional<Failure> failure;
};

/// The Jaumann rate of the deviatoric stress S for velocity gradient L (L_ab = dv_a / dx_b).
template <int D>
Eigen::Matrix<double, D, D> jaumann_rate(const ElasticPlastic& m, const Eigen::Matrix<double, D, D>& S, const Eigen::Matrix<double, D, D>& L) {
  using Tensor = Eigen::Matrix<double, D, D>;
  const Tensor eps = 0.5 * (L + L.transpose()), omega = 0.5 * (L - L.transpose());
  return 2.0 * m.shear_modulus * (eps - eps.trace() / D * Tensor::Identity()) + S * omega.transpose() + omega * S;
}

/// von Mises' equivalent stress sqrt(3/2 S:S).
template <int D>
double equivalent_stress(const Eigen::Matrix<double, D, D>& S) {
  return std::sqrt(1.5 * S.squaredNorm());
}

/// The shear (deviatoric) elastic energy per unit volume, S:S / (4 G).
template <int D>
double shear_energy_density(const ElasticPlastic& m, const Eigen::Matrix<double, D, D>& S) {
  return S.squaredNorm() / (4.0 * m.shear_modulus);
}

/// Radial return of S onto the yield surface with plastic strain eps_p (both updated). Returns
/// the shear energy per unit volume it removed (the plastic dissipation), 0 if S was elastic.
template <int D>
double radial_return(const ElasticPlastic& m, Eigen::Matrix<double, D, D>& S, double& plastic_strain) {
  const double sigma = equivalent_stress<D>(S);
  const double yield = m.yield_stress + m.hardening * plastic_strain;
  if (!(sigma > yield)) return 0.0;
  const double before = shear_energy_density<D>(m, S);
  const double step = (sigma - yield) / (3.0 * m.shear_modulus + m.hardening);
  plastic_strain += step;
  S *= (yield + m.hardening * step) / sigma;
  return before - shear_energy_density<D>(m, S);
}

/// The largest principal value of the Cauchy stress -P I + S (tension positive).
template <int D>
double largest_principal_stress(double pressure, const Eigen::Matrix<double, D, D>& S) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, D, D>> eig(S, Eigen::EigenvaluesOnly);
  return eig.eigenvalues().maxCoeff() - pressure;
}

/// Whether a particle with this pressure, deviatoric stress, plastic strain and plastic work per
/// unit mass fails.
template <int D>
bool fails(const Failure& f, double pressure, const Eigen::Matrix<double, D, D>& S, double plastic_strain, double plastic_work) {
  switch (f.criterion) {
    case Failure::Criterion::stress: return largest_principal_stress<D>(pressure, S) > f.threshold;
    case Failure::Criterion::strain: return plastic_strain > f.threshold;
    case Failure::Criterion::energy: return plastic_work > f.threshold;
  }
  return false;
}

}  // namespace spam::materials
