#pragma once
// Pair potentials as small value types. Each has
//   cutoff()                the range: phi = 0 beyond it,
//   evaluate(r2) -> Pair    phi(r), the radial force factor f = -(dphi/dr) / r (so that the force
//                           on i from j is f * (x_i - x_j)), and phi''(r), for the Laplacian of
//                           the configurational temperature (Eq. 5),
// and nothing else, so that the one pair loop (pair_force.hpp) inlines them (always_inline: a
// lambda nested in the loop otherwise tips the compiler into a call per pair). A potential whose
// force needs nothing but arithmetic also has
//   force_over_r(r2)        f alone, for r2 below the cutoff, on a double or on four lanes
//                           (simd::Double4), which the force loop's vector path uses,
// and most also
//   energy(r2)              phi alone, likewise, for the energy the force loop tallies on the
//                           steps a thermo row reads (pair_force.hpp).
// Units: reduced (the paper's m = 1, and each potential's own energy and length scale).
#include <cmath>
#include <numbers>

#include "spam/core/simd.hpp"
#include "spam/sph/lucy.hpp"

namespace spam::md {

struct Pair {
  double energy = 0.0;           ///< phi(r)
  double force_over_r = 0.0;     ///< -(dphi/dr) / r
  double second_derivative = 0;  ///< d^2 phi / dr^2
};

/// Hoover's smooth short-ranged polynomial (the paper's Eq. 27):
///   phi(r < sqrt 2) = (2 - r^2)^8 - 2 (2 - r^2)^4,
/// maximum 224 at r = 0, minimum -1 at r = 1, value and slope zero at sqrt 2. With s = 2 - r^2:
///   -(dphi/dr)/r = 16 (s^7 - s^3),  phi'' = -16 (s^7 - s^3) + 4 r^2 (56 s^6 - 24 s^2).
struct HooverPolynomial {
  double cutoff() const { return std::numbers::sqrt2; }
  template <class T>
  [[gnu::always_inline]] T force_over_r(T r2) const {
    const T s = 2.0 - r2, s3 = s * s * s;
    return 16.0 * (s3 * s3 * s - s3);
  }
  template <class T>
  [[gnu::always_inline]] T energy(T r2) const {
    const T s = 2.0 - r2, s2 = s * s, s4 = s2 * s2;
    return s4 * s4 - 2.0 * s4;
  }
  [[gnu::always_inline]] Pair evaluate(double r2) const {
    if (r2 >= 2.0) return {};
    const double s = 2.0 - r2, s2 = s * s, s4 = s2 * s2, s6 = s4 * s2;
    const double f = force_over_r(r2);
    return {energy(r2), f, -f + 4.0 * r2 * (56.0 * s6 - 24.0 * s2)};
  }
};

/// Lucy's potential (Eq. 18), phi = w(r) with the D-dimensional normalisation of lucy.hpp. With
/// P = rho^2/2 and m = 1 MD with this potential is SPAM (Eq. 33).
template <int D>
struct LucyPotential {
  explicit LucyPotential(double h) : w(h), inv_h(1.0 / h), k(12.0 * sph::Lucy<D>::normalisation(h) / (h * h)) {}
  sph::Lucy<D> w;
  double inv_h, k;  // 1 / h, and 12 C_D / h^2
  double cutoff() const { return w.range(); }
  /// -(dphi/dr) / r = 12 C_D (1 - r/h)^2 / h^2 below the cutoff (Lucy::minus_derivative_over_r,
  /// with 1/h multiplied rather than divided: the pair loop's per-pair cost is a square root).
  template <class T>
  [[gnu::always_inline]] T force_over_r(T r2) const {
    const T s = 1.0 - simd::sqrt(r2) * inv_h;
    return k * (s * s);
  }
  [[gnu::always_inline]] Pair evaluate(double r2) const {
    const double r = std::sqrt(r2);
    return {w.value(r), r < w.range() ? force_over_r(r2) : 0.0, w.second_derivative(r)};
  }
};

/// The short-range core of SPAM's collapse (the paper's Eq. 45), which keeps particles of the
/// rho^3 - rho^2 fluid from forming strings: phi(r < sigma) = A (sigma^2 - r^2)^4, A = 1 and
/// sigma = 0.6 in the paper. With s = sigma^2 - r^2: -(dphi/dr)/r = 8 A s^3,
/// phi'' = -8 A s^3 + 48 A r^2 s^2.
struct CorePotential {
  double A = 1.0, sigma = 0.6;
  double cutoff() const { return sigma; }
  template <class T>
  [[gnu::always_inline]] T force_over_r(T r2) const {
    const T s = sigma * sigma - r2;
    return 8.0 * A * (s * s * s);
  }
  template <class T>
  [[gnu::always_inline]] T energy(T r2) const {
    const T s = sigma * sigma - r2, s2 = s * s;
    return A * s2 * s2;
  }
  [[gnu::always_inline]] Pair evaluate(double r2) const {
    const double s = sigma * sigma - r2;
    if (s <= 0.0) return {};
    const double s2 = s * s, f = force_over_r(r2);
    return {energy(r2), f, -f + 48.0 * A * r2 * s2};
  }
};

/// Lennard-Jones, truncated at rc and shifted to vanish there:
///   phi(r < rc) = 4 eps [(sigma/r)^12 - (sigma/r)^6] - phi_LJ(rc).
struct LennardJones {
  LennardJones(double epsilon, double sigma, double cut)
      : eps(epsilon), sigma2(sigma * sigma), rc(cut), rc2(cut * cut), shift(raw(cut * cut)) {}
  double eps, sigma2, rc, rc2, shift;
  // rc itself, so that the force loop's test (r^2 < cutoff()^2) is evaluate()'s (r^2 < rc2) to
  // the last bit: force_over_r, which the loop calls, has no test of its own.
  double cutoff() const { return rc; }
  double raw(double r2) const {
    const double s6 = std::pow(sigma2 / r2, 3);
    return 4.0 * eps * (s6 * s6 - s6);
  }
  template <class T>
  [[gnu::always_inline]] T force_over_r(T r2) const {
    const T inv = 1.0 / r2, s6 = sigma2 * sigma2 * sigma2 * inv * inv * inv;
    return 24.0 * eps * inv * (2.0 * s6 * s6 - s6);
  }
  template <class T>
  [[gnu::always_inline]] T energy(T r2) const {
    const T inv = 1.0 / r2, s6 = sigma2 * sigma2 * sigma2 * inv * inv * inv;
    return 4.0 * eps * (s6 * s6 - s6) - shift;
  }
  [[gnu::always_inline]] Pair evaluate(double r2) const {
    if (r2 >= rc2) return {};
    const double inv = 1.0 / r2, s6 = sigma2 * sigma2 * sigma2 * inv * inv * inv, s12 = s6 * s6;
    // phi'' = 4 eps (156 s12 - 42 s6) / r^2
    return {energy(r2), force_over_r(r2), 4.0 * eps * inv * (156.0 * s12 - 42.0 * s6)};
  }
};

}  // namespace spam::md
