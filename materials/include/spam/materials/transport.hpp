#pragma once
// Transport laws for SPAM, in reduced units: Newtonian viscosity, Fourier heat conduction
// (Eq. 15), and Monaghan's artificial viscosity for shocks.
namespace spam::materials {

/// Newtonian viscous stress, added to the pressure tensor:
///   P = p I - eta (grad v + grad v^T - (2/D) (div v) I) - zeta (div v) I,
/// shear viscosity eta, bulk viscosity zeta (constant, as in the paper's Rayleigh-Benard fluid).
struct Viscosity {
  double shear = 0.0, bulk = 0.0;
};

/// Fourier's law Q = -kappa grad T (Eq. 15), constant conductivity kappa.
struct Conduction {
  double kappa = 0.0;
};

/// Monaghan's artificial viscosity (Monaghan & Gingold, J. Comput. Phys. 52, 374 (1983);
/// Monaghan, Annu. Rev. Astron. Astrophys. 30, 543 (1992)): for approaching pairs,
///   Pi_ij = (-alpha c_ij mu_ij + beta mu_ij^2) / rho_ij,  mu_ij = h v_ij.r_ij / (r_ij^2 + eps h^2),
/// with c_ij and rho_ij the pair's mean sound speed and density, added to (P/rho^2)_i +
/// (P/rho^2)_j in the motion and energy equations.
struct ArtificialViscosity {
  double alpha = 1.0, beta = 2.0, epsilon = 0.01;
};

/// Price's artificial conductivity (D. J. Price, J. Comput. Phys. 227, 10040 (2008), Eq. 28 with
/// the signal speed of Eq. 30): the internal energy diffuses between a pair at the rate
///   de_i/dt = sum_j m_j alpha_u v_u (e_i - e_j) / rho_ij  e_ij . grad_i w_ij,
///   v_u = sqrt(|P_i - P_j| / rho_ij),
/// so that a contact discontinuity, where the pressure is continuous but e and rho jump, carries
/// no pressure blip; v_u vanishes where the pressure is uniform, so the term leaves a contact at
/// rest alone once smoothed, and nothing else in pressure equilibrium.
struct ArtificialConductivity {
  double alpha = 1.0;
};

/// Monaghan's artificial stress against the tensile instability (Monaghan, J. Comput. Phys. 159,
/// 290 (2000), the isotropic form for a fluid): where particle i is in tension (p_i < 0) it
/// carries R_i = -epsilon p_i / rho_i^2 (0 in compression), and a pair adds
/// (R_i + R_j) (w(r_ij) / w(spacing))^exponent to (P/rho^2)_i + (P/rho^2)_j: a short-ranged
/// repulsion, strongest for pairs closer than the particle spacing, that only tension switches on.
struct ArtificialStress {
  double epsilon = 0.2, exponent = 4.0, spacing = 1.0;
};

}  // namespace spam::materials
