#pragma once
// Equations of state P(rho, e) for SPAM, in reduced units (m = 1; e is the internal energy per
// unit mass). Two kinds:
//   barotropic   P depends on rho alone, and so does the internal energy, e(rho) = int P / rho^2
//                drho (the work done compressing a unit mass), which makes the SPAM equations
//                with summation density Hamiltonian, Phi = sum_i m e(rho_i) (Eq. 43);
//   thermal      P = (gamma - 1) rho e, with e carried by the energy equation (Eq. 2c).
// Each gives the pressure, the squared sound speed (dP/drho at fixed entropy) for the time-step
// (CFL) estimate, from rho (and e) or from the pressure at hand, and for the thermal one the
// temperature kT = (gamma - 1) e (k = m = 1).
#include <algorithm>
#include <cmath>
#include <string_view>
#include <variant>

namespace spam::materials {

/// P = K rho^gamma. The paper's adiabatic ideal gas, P = rho^2 / 2 (Eqs. 21, 33), is K = 1/2,
/// gamma = 2; with m = 1 its SPAM motion is MD with the Lucy potential (Eq. 33).
struct Polytrope {
  double K = 0.5, gamma = 2.0;
  double pressure(double rho) const { return K * std::pow(rho, gamma); }
  double energy(double rho) const { return K * std::pow(rho, gamma - 1.0) / (gamma - 1.0); }
  double sound_speed2(double rho) const { return gamma * K * std::pow(rho, gamma - 1.0); }
  template <class T>
  T sound_speed2_at(T rho, T P) const { return gamma * P / rho; }
};

/// P = (rho / rho0)^3 - (rho / rho0)^2 (Eq. 37): zero pressure at rho0, tension (P < 0) below
/// it. e(rho) = rho^2 / (2 rho0^3) - rho / rho0^2 + 1 / (2 rho0), zero at rho0; for rho0 = 1 it
/// is (rho - 1)^2 / 2 (Eq. 43). dP/drho < 0 below 2 rho0 / 3: no sound speed there.
struct Polynomial {
  double rho0 = 1.0;
  double pressure(double rho) const {
    const double s = rho / rho0;
    return s * s * s - s * s;
  }
  double energy(double rho) const { return rho * rho / (2 * rho0 * rho0 * rho0) - rho / (rho0 * rho0) + 1.0 / (2 * rho0); }
  double sound_speed2(double rho) const { return std::max(0.0, 3 * rho * rho / (rho0 * rho0 * rho0) - 2 * rho / (rho0 * rho0)); }
  template <class T>
  T sound_speed2_at(T rho, T) const {
    const T c2 = 3 * rho * rho / (rho0 * rho0 * rho0) - 2 * rho / (rho0 * rho0);
    return c2 > T{} ? c2 : T{};
  }
  /// The density of pressure p on the branch rho >= 2 rho0 / 3 where dP/drho >= 0 (p >= -4/27,
  /// the branch's least pressure, below which it gives 2 rho0 / 3): Newton from a density above
  /// the root, where the convex s^3 - s^2 makes the iteration fall to it monotonically.
  double density_at(double p) const {
    if (p <= -4.0 / 27.0) return 2.0 * rho0 / 3.0;
    double s = std::max(1.0, 1.0 + p);
    for (int k = 0; k < 60; ++k) {
      const double step = (s * s * s - s * s - p) / (3 * s * s - 2 * s);
      s -= step;
      if (std::abs(step) < 1e-15 * s) break;
    }
    return rho0 * s;
  }
};

/// Tait's equation (Batchelor; Monaghan, J. Comput. Phys. 110, 399 (1994)), the stiffened
/// liquid of SPH codes: P = B [(rho / rho0)^gamma - 1], B = rho0 c0^2 / gamma, so that c = c0 at
/// rho0. e(rho) = B / ((gamma - 1) rho0) [(rho / rho0)^(gamma - 1) - 1] + B (1 / rho - 1 / rho0).
struct Tait {
  double rho0 = 1.0, c0 = 10.0, gamma = 7.0;
  double B() const { return rho0 * c0 * c0 / gamma; }
  double pressure(double rho) const { return B() * (power(rho / rho0, gamma) - 1.0); }
  double energy(double rho) const {
    return B() / ((gamma - 1.0) * rho0) * (std::pow(rho / rho0, gamma - 1.0) - 1.0) + B() * (1.0 / rho - 1.0 / rho0);
  }
  double sound_speed2(double rho) const { return c0 * c0 * power(rho / rho0, gamma - 1.0); }
  template <class T>
  T sound_speed2_at(T rho, T P) const { return gamma * (P + B()) / rho; }
  /// x^n: by repeated squaring where n is a whole number from 1 to 16 (Tait's usual 7 and its 6:
  /// a few multiplications, within a few units in the last place of std::pow, which took a tenth
  /// of a liquid's evaluation), else std::pow.
  static double power(double x, double n) {
    if (!(n >= 1.0 && n <= 16.0 && n == std::floor(n))) return std::pow(x, n);
    double result = 1.0;
    for (int k = int(n); k > 0; k >>= 1, x *= x)
      if (k & 1) result *= x;
    return result;
  }
  /// The density of pressure p > -B (a tension at or beyond -B, which no density gives, is taken
  /// as that of 1 + p / B = 1e-6).
  double density_at(double p) const { return rho0 * std::pow(std::max(1e-6, 1.0 + p / B()), 1.0 / gamma); }
};

/// The ideal gas with the energy equation: P = (gamma - 1) rho e, kT = (gamma - 1) e (per unit
/// mass, k = m = 1), c^2 = gamma (gamma - 1) e. In D dimensions the monatomic gas has
/// gamma = 1 + 2 / D (2 in 2 D: the adiabatic form above with K = e / rho).
struct IdealGas {
  double gamma = 2.0;
  double pressure(double rho, double e) const { return (gamma - 1.0) * rho * e; }
  double temperature(double e) const { return (gamma - 1.0) * e; }
  double energy_at(double kT) const { return kT / (gamma - 1.0); }
  double sound_speed2(double e) const { return std::max(0.0, gamma * (gamma - 1.0) * e); }
  template <class T>
  T sound_speed2_at(T rho, T P) const {
    const T c2 = gamma * P / rho;
    return c2 > T{} ? c2 : T{};
  }
};

/// One of the above, chosen in the case file.
class EquationOfState {
 public:
  using Model = std::variant<Polytrope, Polynomial, Tait, IdealGas>;
  EquationOfState(Model m) : m_(m) {}  // NOLINT: implicit from any model

  /// True for the ideal gas, whose particles carry the energy equation.
  bool thermal() const { return std::holds_alternative<IdealGas>(m_); }
  const Model& model() const { return m_; }

  double pressure(double rho, double e) const {
    return std::visit(
        [&](const auto& m) {
          if constexpr (requires { m.pressure(rho, e); }) return m.pressure(rho, e);
          else return m.pressure(rho);
        },
        m_);
  }
  double sound_speed2(double rho, double e) const {
    return std::visit(
        [&](const auto& m) {
          if constexpr (std::is_same_v<std::decay_t<decltype(m)>, IdealGas>) return m.sound_speed2(e);
          else return m.sound_speed2(rho);
        },
        m_);
  }
  /// The same from the pressure P already computed at rho (and e): gamma P / rho for the power
  /// laws, gamma (P + B) / rho for Tait's, so that no power is taken again (a run's CFL check
  /// after every step reads it; each model's form takes a double or four lanes). Equal to
  /// sound_speed2 to round-off.
  double sound_speed2_at(double rho, double P) const {
    return std::visit([&](const auto& m) { return m.sound_speed2_at(rho, P); }, m_);
  }
  /// Barotropic models: the internal energy per unit mass at density rho.
  double energy(double rho) const {
    return std::visit(
        [&](const auto& m) {
          if constexpr (requires { m.energy(rho); }) return m.energy(rho);
          else return 0.0;
        },
        m_);
  }
  /// The density where a barotropic model's pressure changes sign from tension to compression
  /// (rho0 of Eq. 37 and of Tait's equation; 0 for the polytrope and the gas, never in tension).
  double zero_pressure_density() const {
    if (const auto* p = std::get_if<Polynomial>(&m_)) return p->rho0;
    if (const auto* t = std::get_if<Tait>(&m_)) return t->rho0;
    return 0.0;
  }
  /// A liquid's (Tait, polynomial) density at pressure p, the inverse of `pressure`; the other
  /// models have none (0).
  double density_at(double p) const {
    return std::visit(
        [&](const auto& m) {
          if constexpr (requires { m.density_at(p); }) return m.density_at(p);
          else return 0.0;
        },
        m_);
  }
  /// Thermal model: kT from e; barotropic models have no temperature of their own (0).
  double temperature(double e) const { return thermal() ? std::get<IdealGas>(m_).temperature(e) : 0.0; }
  /// Thermal model: e from kT (its inverse).
  double energy_at(double kT) const { return std::get<IdealGas>(m_).energy_at(kT); }

 private:
  Model m_;
};

}  // namespace spam::materials
