#pragma once
// Density diffusion for the continuity density of a weakly compressible liquid: delta-SPH
// (Molteni & Colagrossi, Comput. Phys. Commun. 180, 861 (2009)) with the hydrostatic correction
// of Fourtakas, Dominguez, Vacondio & Rogers (Comput. Fluids 190, 346 (2019)), as DualSPHysics
// uses it. A pair adds to the density rates
//   drho_i/dt += V_j psi_ij,  drho_j/dt -= V_i psi_ij,  V = m / rho,
//   psi_ij = 2 delta (h/2) c0 (rho_j - rho_i - rho^H_ij) F_ij,  F = -w'(r) / r,
// the pair form of delta (h/2) c0 lap rho (Brookshaw's, as for heat: heat.hpp), which damps the
// density's (and so the pressure's) high-wavenumber noise that the continuity equation lets
// grow. h/2 is the smoothing length of the kernels of support 2h (the h of the papers and of
// DualSPHysics: delta = 0.1 there), h the kernel range here; c0 the sound speed at the rest
// density. rho^H_ij is the hydrostatic density difference between the two under gravity g,
//   rho^H_ij = rho_ij g.(x_j - x_i) / c_ij^2,
// rho_ij and c_ij^2 the pair's mean density and squared sound speed: the diffusion then leaves
// alone the profile with dp = c^2 drho = rho g.dx, the hydrostatic one. (Fourtakas et al. take
// rho0 ((1 + rho0 g z_ij / B)^(1/gamma) - 1) for Tait's liquid, which is that difference at the
// free surface; at depth it is too large by the liquid's compression, (rho / rho0)^(gamma - 1):
// for a 1% compressed Tait liquid (gamma = 7) its fixed point is a pressure gradient 3% too
// steep, derived here, not measured apart from the settling's other errors.)
// Without the correction the diffusion would flatten the hydrostatic density profile. The volume
// sum sum_i V_i rho_i is kept: the pair's two shares cancel in it.
#include <cmath>

#include "spam/core/vec.hpp"

namespace spam::sph {

/// delta-SPH's coefficient, and whether it takes the hydrostatic correction.
struct DensityDiffusion {
  double delta = 0.1;
  bool hydrostatic = true;  ///< Fourtakas et al.'s correction (with gravity)
};

/// psi_ij: what particle i's density rate gains per unit volume of its partner j (and j's loses
/// per unit volume of i), at separation r = x_i - x_j with F = -(dw/dr)/r, kernel range h, the
/// squared sound speeds c2 of the two, the rest sound speed c0 and gravity g (zero: no
/// correction).
template <int D>
[[gnu::always_inline]] inline double density_diffusion(const DensityDiffusion& d, double rhoi, double rhoj, double c2i, double c2j, const Vec<D>& r, double F, double h,
                         double c0, const Vec<D>& g) {
  const double hydrostatic = d.hydrostatic ? (rhoi + rhoj) * g.dot(-r) / (c2i + c2j) : 0.0;  // rho_ij g.(x_j - x_i) / c_ij^2
  return 2.0 * d.delta * 0.5 * h * c0 * (rhoj - rhoi - hydrostatic) * F;
}

}  // namespace spam::sph
