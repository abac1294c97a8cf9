#pragma once
// Heat conduction by Fourier's law (the paper's Eq. 15), div(kappa grad T) / rho in the energy
// equation, as one pair sum (Brookshaw, Proc. Astron. Soc. Aust. 6, 207 (1985); Cleary &
// Monaghan, J. Comput. Phys. 148, 227 (1999)):
//   de_i/dt = sum_j m_j 2 kappa (T_i - T_j) w'(r_ij) / r_ij / (rho_i rho_j).
// Taking it as the gradient of a gradient instead leaves the odd-even (checkerboard)
// temperature mode undamped, which walls at two temperatures excite. The pair's two shares are
// equal and opposite (per unit mass of the partner), so the heat cancels over the particles.

namespace spam::sph {

/// What particle i gains per unit time and unit mass of its partner o at temperatures T_i, T_o
/// and densities rho_i, rho_o, with f = -(dw/dr) / r at their separation: 2 kappa (T_i - T_o)
/// w'(r) / r / (rho_i rho_o).
inline double brookshaw_heat(double kappa, double Ti, double To, double f, double rhoi, double rhoo) {
  return -2.0 * kappa * (Ti - To) * f / (rhoi * rhoo);
}

}  // namespace spam::sph
