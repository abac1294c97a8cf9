#pragma once
// The SPAM continuum equations (the paper's Sec. VIII) as one term over the shared neighbour
// list, templated on the kernel K so that the pair loops inline it. Per particle i, with
// grad_i w_ij the kernel gradient at x_i - x_j and v_ij = v_i - v_j:
//
//   density     rho_i = sum_j m w_ij, self term included (summation, Eq. 30a), or
//               drho_i/dt = sum_j m v_ij . grad_i w_ij (continuity, Eq. 31b);
//   gradients   (grad v)_i = sum_j m (v_j - v_i) grad_i w_ij / rho_i (only with viscosity);
//   stress      P_i = p(rho_i, e_i) I - eta (grad v + grad v^T - (2/D) div v I) - zeta div v I;
//   motion      dv_i/dt = -sum_j m [(P/rho^2)_i + (P/rho^2)_j + Pi_ij I] . grad_i w_ij  (Eq. 32b),
//               Pi_ij Monaghan's artificial viscosity (if set), and his artificial stress
//               (R_i + R_j) f_ij^n against the tensile instability (if set; transport.hpp);
//   energy      de_i/dt = 1/2 sum_j m v_ij . [(P/rho^2)_i + (P/rho^2)_j + Pi_ij I] . grad_i w_ij
//                         + sum_j m 2 kappa / (rho_i rho_j) (T_i - T_j) w'(r_ij) / r_ij,
//               the work and heat of Eq. 2c in conservative form (summed over particles the work
//               balances the kinetic energy change pair by pair, and the heat cancels). The heat
//               term is Fourier's law (Eq. 15), div(kappa grad T) / rho, as one pair sum
//               (Brookshaw, Proc. Astron. Soc. Aust. 6, 207 (1985); Cleary & Monaghan,
//               J. Comput. Phys. 148, 227 (1999)): taking it as the gradient of a gradient instead
//               leaves the odd-even (checkerboard) temperature mode undamped, which walls at two
//               temperatures excite;
//   XSPH        dx_i/dt = v_i + eps sum_j m (v_j - v_i) w_ij / rho_ij (Monaghan; Eq. 34 with
//               eps = 1), rho_ij the arithmetic or geometric mean density;
//   gravity     dv_i/dt += g, a uniform field (the fluid's own, so that it can be set from the
//               Rayleigh number of the fluid between its walls, Eq. 36), potential -m g.x_i;
//   solid       with an elastic-plastic model (materials/solid.hpp) the stress gains the
//               deviatoric stress S_i, a state variable with the Jaumann rate from (grad v)_i,
//               returned to the yield surface after every step (after_step), where failure is
//               also decided; the artificial stress then takes Monaghan's tensor form.
//
// Mass and momentum are conserved exactly (every pair term is antisymmetric); energy, K + sum m
// e_i, up to the integrator's error. With a barotropic EOS and summation density the energy is
// e(rho_i) and the motion is Hamiltonian with Phi = sum_i m e(rho_i) (Eq. 43): the term is then
// conservative. With P = rho^2 / 2, m = 1 and Lucy's kernel it is MD with the pair potential w
// (Eq. 33).
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "spam/core/parallel.hpp"
#include "spam/core/term.hpp"
#include "spam/materials/eos.hpp"
#include "spam/materials/solid.hpp"
#include "spam/materials/transport.hpp"
#include "spam/sph/pairs.hpp"

namespace spam::sph {

/// Monaghan's XSPH velocity (Eq. 34).
struct Xsph {
  double epsilon = 1.0;
  bool geometric = false;  ///< geometric rather than arithmetic mean density
};

/// A flat wall bounding the fluid, imposed with mirror-image ("ghost") particles (Kum, Hoover &
/// Hoover, Phys. Rev. E 68, 017701 (2003)): each particle j within h of the wall has an image
/// x_j' = x_j - 2 (n.x_j - offset) n outside it, with the same density, so that sums over real
/// and image particles see no surface there, and with a velocity and temperature chosen so that
/// their averages with the real particles satisfy the wall's condition:
///   no-slip     v' = 2 u - v (the mean of v and v' is the wall velocity u),
///   free-slip   v' = v - 2 ((v - u).n) n (the normal component reverses),
///   temperature T' = 2 T_w - T with a wall temperature T_w; T' = T (no heat flux) without one.
/// The images carry the mirrored velocity and temperature gradients, and the wall acts on the
/// real particles only: it takes up momentum, and with T_w exchanges heat. n is the unit normal
/// pointing into the fluid (any orientation); the fluid is where n.x > offset. Images of images
/// (corners of two walls) are not made: walls should be more than 2h apart where they meet.
struct Mirror {
  std::vector<double> normal;         ///< D components, normalised on construction
  double offset = 0.0;
  bool no_slip = true;
  std::vector<double> velocity;       ///< D components (empty: at rest)
  std::optional<double> temperature;  ///< kT_w, for the ideal gas with the energy equation
};

/// What the fluid is made of and which equations it uses: the case lists only what the scene needs.
struct FluidModel {
  materials::EquationOfState eos{materials::Polytrope{}};
  bool continuity = false;  ///< density from Eq. 31b (a state field) instead of the sum Eq. 30a
  std::optional<double> start_density;  ///< continuity: the initial density (else the summation density)
  std::optional<materials::Viscosity> viscosity;
  std::optional<materials::Conduction> conduction;
  std::optional<materials::ArtificialViscosity> artificial;
  std::optional<materials::ArtificialStress> artificial_stress;
  std::optional<Xsph> xsph;
  std::vector<Mirror> mirrors;
  std::vector<double> gravity;  ///< D components (empty: none)
  std::optional<materials::ElasticPlastic> solid;  ///< a deviatoric stress: an elastic-plastic solid
};

/// The layer between two parallel walls at fixed temperatures, for the Rayleigh number.
struct HeatedLayer {
  int axis = -1;           ///< the walls' normal axis
  double height = 0.0;     ///< H, the distance between the walls
  double hot = 0.0, cold = 0.0;
  std::size_t hot_wall = 0;  ///< its index among the model's mirrors
};

/// The two walls at a temperature, if there are exactly two, parallel, facing each other and
/// normal to an axis.
inline std::optional<HeatedLayer> heated_layer(const FluidModel& m) {
  std::vector<std::size_t> k;
  for (std::size_t i = 0; i < m.mirrors.size(); ++i)
    if (m.mirrors[i].temperature) k.push_back(i);
  if (k.size() != 2) return std::nullopt;
  const Mirror &a = m.mirrors[k[0]], &b = m.mirrors[k[1]];
  const auto norm = [](const std::vector<double>& n) {
    double s = 0.0;
    for (const double c : n) s += c * c;
    return std::sqrt(s);
  };
  const double na = norm(a.normal), nb = norm(b.normal);
  HeatedLayer l;
  for (std::size_t d = 0; d < a.normal.size(); ++d) {
    if (std::abs(std::abs(a.normal[d]) / na - 1.0) < 1e-12) l.axis = int(d);
  }
  if (l.axis < 0 || b.normal.size() != a.normal.size()) return std::nullopt;
  for (std::size_t d = 0; d < a.normal.size(); ++d)
    if (std::abs(a.normal[d] / na + b.normal[d] / nb) > 1e-12) return std::nullopt;
  l.height = std::abs(a.offset / na + b.offset / nb);  // n.x = o_a and -n.x = o_b
  if (!(l.height > 0.0)) return std::nullopt;
  const bool a_hot = *a.temperature >= *b.temperature;
  l.hot = a_hot ? *a.temperature : *b.temperature;
  l.cold = a_hot ? *b.temperature : *a.temperature;
  l.hot_wall = a_hot ? k[0] : k[1];
  return l;
}

/// R / g = H^4 (dT / H) / (nu D_T) (Eq. 36) for the fluid of mean density rho between the walls
/// of `layer`: kinematic viscosity nu = eta / rho, thermal diffusivity D_T = kappa / (rho c_v),
/// c_v = de/dT = 1 / (gamma - 1) for the ideal gas.
inline double rayleigh_per_gravity(const FluidModel& m, const HeatedLayer& layer, double rho) {
  const auto& gas = std::get<materials::IdealGas>(m.eos.model());
  const double nu = m.viscosity->shear / rho, diffusivity = m.conduction->kappa * (gas.gamma - 1.0) / rho;
  return std::pow(layer.height, 3) * (layer.hot - layer.cold) / (nu * diffusivity);
}

/// What rezoning (rezone.hpp) needs of the continuum term, whatever its kernel.
template <int D>
class Continuum {
 public:
  virtual ~Continuum() = default;
  /// Whether the density is a state field (continuity), which splitting and merging can carry.
  virtual bool continuity_density() const = 0;
  /// The energy per unit mass that particle i stores as a function of its own variables (for a
  /// barotropic model e(rho_i), for a solid plus S:S / (4 G rho_i)); 0 where the stored energy is
  /// itself a field that merging averages (the ideal gas's energy).
  virtual double stored_energy(const State<D>& y, std::size_t i) const = 0;
  /// The per-unit-mass field that takes up what a merge dissipates (a solid's heat, the gas's
  /// energy), if the model has one.
  virtual std::optional<std::size_t> heat_field() const = 0;
};

template <int D, class K>
class Fluid final : public Term<D>, public Continuum<D> {
 public:
  using Tensor = Eigen::Matrix<double, D, D>;
  static_assert(sizeof(Tensor) == D * D * sizeof(double), "tensors are scattered as plain arrays of doubles");

  Fluid(K kernel, FluidModel model) : w_(kernel), m_(std::move(model)) {
    for (const Mirror& mirror : m_.mirrors) {
      Wall wall;
      for (int a = 0; a < D; ++a) {
        wall.n[a] = mirror.normal.at(std::size_t(a));
        wall.u[a] = mirror.velocity.empty() ? 0.0 : mirror.velocity.at(std::size_t(a));
      }
      wall.offset = mirror.offset / wall.n.norm();
      wall.n.normalize();
      wall.R = Tensor::Identity() - 2.0 * wall.n * wall.n.transpose();
      wall.no_slip = mirror.no_slip;
      wall.temperature = mirror.temperature;
      walls_.push_back(wall);
    }
    for (std::size_t a = 0; a < m_.gravity.size(); ++a) g_[Eigen::Index(a)] = m_.gravity[a];
    if (m_.artificial_stress) w_spacing_ = w_.value(m_.artificial_stress->spacing);
  }

  std::string_view name() const override { return "spam"; }
  double cutoff() const override { return w_.range(); }

  TermTraits traits() const override {
    const bool dissipative = m_.viscosity || m_.conduction || m_.artificial;
    TermTraits t;
    t.velocity_dependent = dissipative || m_.continuity || m_.eos.thermal() || m_.xsph || m_.solid;
    t.projects = bool(m_.solid);
    t.unequal_masses = true;
    t.changes_dxdt = bool(m_.xsph);
    // The artificial stress depends on the positions alone, but derives from no potential.
    t.conservative = !t.velocity_dependent && !m_.artificial_stress;
    return t;
  }

  StateLayout variables() const override {
    StateLayout l;
    if (m_.continuity) l.fields.push_back("density");
    if (m_.eos.thermal()) l.fields.push_back("energy");
    if (m_.solid) {
      for (const auto& [a, b] : components()) l.fields.push_back(std::string("stress_") + "xyz"[a] + "xyz"[b]);
      for (const char* f : {"plastic_strain", "plastic_work", "failure_energy", "damage"}) l.fields.push_back(f);
      if (solid_heat()) l.fields.push_back("heat");
    }
    return l;
  }
  void bind(const State<D>& y) override {
    if (m_.continuity) density_field_ = y.field_index("density");
    if (m_.eos.thermal()) energy_field_ = y.field_index("energy");
    if (m_.solid) {
      for (std::size_t k = 0; k < components().size(); ++k) {
        const auto [a, b] = components()[k];
        stress_field_[k] = y.field_index(std::string("stress_") + "xyz"[a] + "xyz"[b]);
      }
      plastic_strain_field_ = y.field_index("plastic_strain");
      plastic_work_field_ = y.field_index("plastic_work");
      failure_field_ = y.field_index("failure_energy");
      damage_field_ = y.field_index("damage");
      if (solid_heat()) heat_field_ = y.field_index("heat");
    }
  }
  /// A continuity density starts from the summation density of the initial positions, or from
  /// the model's start_density (a solid's free surface then starts at its bulk density).
  void prepare(const Context<D>& c, State<D>& y) const override {
    if (!m_.continuity) return;
    auto f = y.field(density_field_);
    if (m_.start_density) return std::fill(f.begin(), f.end(), *m_.start_density);
    std::vector<double> rho;
    summation_density(c, y, rho);
    std::copy(rho.begin(), rho.end(), f.begin());
  }

  void add_rates(const Context<D>& c, const State<D>& y, State<D>& dydt) const override {
    const std::size_t n = y.particles();
    const auto mass = masses(c);
    densities(c, y, rho_);
    const auto v = y.v();
    const std::span<const double> e = m_.eos.thermal() ? y.field(energy_field_) : std::span<const double>{};
    const auto T = [&](std::size_t j) { return m_.eos.temperature(e[j]); };

    // Per particle: pressure p / rho^2, sound speed, and with viscosity the velocity gradient
    // (grad v)_i from the real and the image neighbours.
    p_.resize(n);
    c2_.resize(n);
    parallel_for(n, [&](std::size_t i) {
      const double ei = e.empty() ? 0.0 : e[i];
      p_[i] = pressure(y, i, rho_[i], ei) / (rho_[i] * rho_[i]);
      if (m_.artificial) c2_[i] = m_.eos.sound_speed2(rho_[i], ei);  // only the artificial viscosity reads it
    });
    if (pressure_only()) {
      add_pressure_rates(c, y, dydt);
      if (!m_.gravity.empty()) dydt.v().colwise() += g_;
      return;
    }
    s_.resize(n);
    gradv_.assign(n, Tensor::Zero());
    if (m_.viscosity || m_.solid) {
      scatter_add(n, std::span<double>(reinterpret_cast<double*>(gradv_.data()), n * D * D), scratch_, [&](std::size_t begin, std::size_t end, std::span<double> out) {
        const auto G = [&](std::size_t i) { return Eigen::Map<Tensor>(out.data() + D * D * i); };
        for_pairs(c, y, begin, end, [&](std::size_t i, std::size_t j, const Vec<D>& r, double f) {
          const Vec<D> g = -f * r;  // grad_i w_ij; grad_j w_ji = -g
          const Vec<D> dv = v.col(Eigen::Index(j)) - v.col(Eigen::Index(i));
          G(i) += mass(j) * g * dv.transpose();
          G(j) += mass(i) * g * dv.transpose();  // (v_i - v_j) grad_j w_ji
        });
        for_images(c, y, begin, end, [&](std::size_t i, std::size_t j, const Wall& wall, const Vec<D>& r, double f) {
          const Vec<D> g = -f * r;
          G(i) += mass(j) * g * (image_velocity(wall, v.col(Eigen::Index(j))) - v.col(Eigen::Index(i))).transpose();
        });
      }, c.neighbours->row_starts(), D * D);
      parallel_for(n, [&](std::size_t i) { gradv_[i] /= rho_[i]; });
    }
    R_.resize(n);
    tensile_.resize(n);
    parallel_for(n, [&](std::size_t i) {
      const Tensor elastic = elastic_stress(y, i, p_[i], rho_[i]);
      s_[i] = stress(elastic, rho_[i], gradv_[i]);
      R_[i] = tension(elastic);
      tensile_[i] = !R_[i].isZero(0.0);
    });

    // Offsets of the parts of dydt this term writes, the same in every thread's copy of it.
    const auto offset = [&](std::span<double> part) { return std::size_t(part.data() - dydt.data().data()); };
    const std::size_t at_v = offset(std::span<double>(dydt.v().data(), D * n));
    const std::size_t at_e = m_.eos.thermal() ? offset(dydt.field(energy_field_)) : 0;
    const std::size_t at_rho = m_.continuity ? offset(dydt.field(density_field_)) : 0;
    const std::size_t at_heat = solid_heat() ? offset(dydt.field(heat_field_)) : 0;
    const double h = w_.range();
    // The interaction of i with a partner (a real particle j, or an image of one): stress over
    // rho^2, temperature, velocity, density and sound speed of the partner. Returns what i gets
    // per unit mass of the partner; a real partner gets the opposite (or, for the symmetric
    // parts, the same) per unit mass of i.
    struct Effect {
      Vec<D> accel, drift;
      double work, heat, drho, remedy;
    };
    const double kappa = m_.conduction ? m_.conduction->kappa : 0.0;
    const auto interact = [&](std::size_t i, const Tensor& s_o, double T_o, const Vec<D>& v_o, double rho_o, double c2_o,
                              const Tensor& R_o, bool tensile_o, const Vec<D>& r, double f) {
      const Vec<D> g = -f * r;  // grad_i w(x_i - x_o)
      const Vec<D> vio = v.col(Eigen::Index(i)) - v_o;
      Tensor A = s_[i] + s_o;
      double remedy = 0.0;  // the work of the artificial viscosity and stress, for a solid's heat
      if (m_.artificial || m_.artificial_stress) {
        Tensor X = Tensor::Zero();
        if (m_.artificial) X.diagonal().array() += artificial(c2_[i], c2_o, rho_[i], rho_o, r, vio, h);
        if (m_.artificial_stress && (tensile_[i] || tensile_o))
          X += (R_[i] + R_o) * std::pow(w_.value(r.norm()) / w_spacing_, m_.artificial_stress->exponent);
        A += X;
        if (m_.solid) remedy = 0.5 * vio.dot(X * g);
      }
      const Vec<D> Ag = A * g;
      // Heat: 2 kappa m (T_i - T_o) w'(r) / r / (rho_i rho_o), with w'(r) / r = -f.
      const double heat = kappa > 0.0 ? -2.0 * kappa * (T(i) - T_o) * f / (rho_[i] * rho_o) : 0.0;
      Effect out{-Ag, Vec<D>::Zero(), 0.5 * vio.dot(Ag), heat, vio.dot(g), remedy};
      if (m_.xsph) {
        const double mean = m_.xsph->geometric ? std::sqrt(rho_[i] * rho_o) : 0.5 * (rho_[i] + rho_o);
        out.drift = -(m_.xsph->epsilon * w_.value(r.norm()) / mean) * vio;
      }
      return out;
    };
    scatter_add(n, dydt.data(), scratch_, [&](std::size_t begin, std::size_t end, std::span<double> out) {
      ColumnsMap<D> a(out.data() + at_v, D, Eigen::Index(n)), dx(out.data(), D, Eigen::Index(n));
      // i's share of the effect x, whose partner has mass mp; sign -1 for the partner's share.
      const auto apply = [&](std::size_t i, const Effect& x, double sign, double mp) {
        a.col(Eigen::Index(i)) += (sign * mp) * x.accel;
        if (m_.eos.thermal()) out[at_e + i] += mp * (x.work + sign * x.heat);
        if (m_.continuity) out[at_rho + i] += mp * x.drho;
        if (at_heat) out[at_heat + i] += mp * x.remedy;
        if (m_.xsph) dx.col(Eigen::Index(i)) += (sign * mp) * x.drift;
      };
      for_pairs(c, y, begin, end, [&](std::size_t i, std::size_t j, const Vec<D>& r, double f) {
        const Effect x = interact(i, s_[j], kappa > 0.0 ? T(j) : 0.0, v.col(Eigen::Index(j)), rho_[j], c2_[j], R_[j], tensile_[j], r, f);
        apply(i, x, 1.0, mass(j));
        apply(j, x, -1.0, mass(i));
      });
      // An image at a wall temperature has the mirrored temperature T' = 2 T_w - T in its
      // pressure too (taken as 0 where that is negative), so that the pressure continues through
      // the wall as the temperature does: a hydrostatic gradient, which the walls must hold
      // against gravity, is then the same at the wall as in the bulk.
      for_images(c, y, begin, end, [&](std::size_t i, std::size_t j, const Wall& wall, const Vec<D>& r, double f) {
        double p_o = p_[j], c2_o = c2_[j];
        if (wall.temperature) {
          const double e_o = m_.eos.energy_at(std::max(0.0, image_temperature(wall, T(j))));
          p_o = m_.eos.pressure(rho_[j], e_o) / (rho_[j] * rho_[j]);
          c2_o = m_.eos.sound_speed2(rho_[j], e_o);
        }
        // The image's elastic stress is the reflection R s R of j's.
        const Tensor elastic_o = wall.R * elastic_stress(y, j, p_o, rho_[j]) * wall.R;
        const Tensor s_o = stress(elastic_o, rho_[j], image_gradient(wall, gradv_[j]));
        const double T_o = kappa > 0.0 ? image_temperature(wall, T(j)) : 0.0;
        const Tensor R_o = tension(elastic_o);
        apply(i, interact(i, s_o, T_o, image_velocity(wall, v.col(Eigen::Index(j))), rho_[j], c2_o, R_o, !R_o.isZero(0.0), r, f), 1.0, mass(j));
      });
    }, c.neighbours->row_starts());
    if (!m_.gravity.empty()) dydt.v().colwise() += g_;
    if (m_.solid) {
      // The Jaumann rate of S from L = (grad v)^T (gradv_ holds d v_b / d x_a at (a, b)); a
      // damaged particle keeps S = 0.
      const auto damage = y.field(damage_field_);
      parallel_for(n, [&](std::size_t i) {
        if (damage[i] > 0.0) return;
        const Tensor rate = materials::jaumann_rate<D>(*m_.solid, deviator(y, i), gradv_[i].transpose());
        for (std::size_t k = 0; k < components().size(); ++k) {
          const auto [a, b] = components()[k];
          dydt.field(stress_field_[k])[i] = rate(a, b);
        }
      });
    }
  }

  /// Whether the stress is the pressure alone and the fluid has no walls: no viscosity, heat
  /// conduction, artificial viscosity or stress, XSPH or solid. add_rates then takes the pair
  /// loop of add_pressure_rates, the general one's terms with the stress a scalar.
  bool pressure_only() const {
    return !m_.viscosity && !m_.conduction && !m_.artificial && !m_.artificial_stress && !m_.xsph && !m_.solid && walls_.empty();
  }

  /// The solid's radial return onto the yield surface, then its failure test, after each step:
  /// the shear energy the return removes is added to plastic_work, the energy a failing particle
  /// releases to failure_energy (both per unit mass).
  bool after_step(const Context<D>& c, State<D>& y) const override {
    if (!m_.solid) return false;
    const materials::ElasticPlastic& solid = *m_.solid;
    std::vector<double> rho;
    densities(c, y, rho);
    auto eps_p = y.field(plastic_strain_field_), work = y.field(plastic_work_field_);
    auto released = y.field(failure_field_), damage = y.field(damage_field_);
    parallel_for(y.particles(), [&](std::size_t i) {
      if (damage[i] > 0.0) return;
      Tensor S = deviator(std::as_const(y), i);
      work[i] += materials::radial_return<D>(solid, S, eps_p[i]) / rho[i];
      const double p = m_.eos.pressure(rho[i], 0.0);
      if (solid.failure && materials::fails<D>(*solid.failure, p, S, eps_p[i], work[i])) {
        damage[i] = 1.0;
        released[i] += materials::shear_energy_density<D>(solid, S) / rho[i] + m_.eos.energy(rho[i]) - failed_energy(rho[i]);
        S.setZero();
      }
      set_deviator(y, i, S);
    });
    return true;
  }

  /// Barotropic: sum_i m e(rho_i) (Eq. 43); with the energy equation: the internal energy sum_i m
  /// e_i; with gravity, plus -sum_i m g.x_i.
  double potential_energy(const Context<D>& c, const State<D>& y) const override {
    const auto mass = masses(c);
    double u = 0.0;
    if (!m_.gravity.empty())
      for (std::size_t i = 0; i < y.particles(); ++i) u -= mass(i) * g_.dot(y.x().col(Eigen::Index(i)));
    if (m_.eos.thermal()) {
      const auto e = y.field(energy_field_);
      for (std::size_t i = 0; i < e.size(); ++i) u += mass(i) * e[i];
      return u;
    }
    std::vector<double> rho;
    densities(c, y, rho);
    if (!m_.solid) {
      for (std::size_t i = 0; i < rho.size(); ++i) u += mass(i) * m_.eos.energy(rho[i]);
      return u;
    }
    const SolidEnergies s = solid_energies(c, y, rho);
    return u + s.volumetric + s.shear + s.plastic + s.failure + s.heat;
  }

  bool continuity_density() const override { return m_.continuity; }
  double stored_energy(const State<D>& y, std::size_t i) const override {
    if (m_.eos.thermal()) return 0.0;
    const double rho = y.field(density_field_)[i];
    double e = damaged(y, i) ? failed_energy(rho) : m_.eos.energy(rho);
    if (m_.solid) e += materials::shear_energy_density<D>(*m_.solid, deviator(y, i)) / rho;
    return e;
  }
  std::optional<std::size_t> heat_field() const override {
    if (m_.solid) return heat_field_;
    if (m_.eos.thermal()) return energy_field_;
    return std::nullopt;
  }

  /// The fastest signal over the kernel range, max_i (c_i + |v_i|) / h: the CFL estimate.
  std::pair<double, long> signal_rate(const Context<D>& c, const State<D>& y) const override {
    std::vector<double> rho;
    densities(c, y, rho);
    double best = 0.0;
    long who = -1;
    for (std::size_t i = 0; i < y.particles(); ++i) {
      const double e = m_.eos.thermal() ? y.field(energy_field_)[i] : 0.0;
      double c2 = m_.eos.sound_speed2(rho[i], e);
      if (m_.solid) c2 += 2.0 * (1.0 - 1.0 / D) * m_.solid->shear_modulus / rho[i];  // c_L^2 = (K + 2 (1 - 1/D) G) / rho
      const double s = (std::sqrt(c2) + y.v().col(Eigen::Index(i)).norm()) / w_.range();
      if (s > best) best = s, who = long(i);
    }
    return {best, who};
  }

  /// With walls at a temperature: wall_heat_<k>, the heat per unit time flowing into the fluid
  /// through wall k (from its image interactions). With exactly two such walls, parallel and
  /// normal to an axis, also nusselt: the heat through the hotter wall over the conduction of a
  /// fluid at rest, kappa (T_hot - T_cold) / H times the wall's area (the box's extent along the
  /// other axes). kappa is the case's constant conductivity.
  ///
  /// A solid reports its energy accounting: volumetric_energy sum_i m e(rho_i) (with e(max(rho,
  /// rho_0)) for a damaged particle), shear_energy sum_i m S_i:S_i / (4 G rho_i), plastic_work and
  /// failure_energy (the energy dissipated by the radial return and released at failure), and
  /// heat (the work of the artificial viscosity and stress, and what rezoning's merges
  /// dissipate), and damaged_fraction, the fraction of the mass that has failed.
  std::vector<std::pair<std::string, double>> observables(const Context<D>& c, const State<D>& y) const override {
    if (m_.solid) {
      std::vector<double> rho;
      densities(c, y, rho);
      const SolidEnergies s = solid_energies(c, y, rho);
      const auto damage = y.field(damage_field_);
      const auto mass = masses(c);
      double damaged = 0.0, total = 0.0;
      for (std::size_t i = 0; i < damage.size(); ++i) {
        total += mass(i);
        if (damage[i] > 0.0) damaged += mass(i);
      }
      std::vector<std::pair<std::string, double>> out{{"volumetric_energy", s.volumetric}, {"shear_energy", s.shear}, {"plastic_work", s.plastic},
                                                      {"failure_energy", s.failure}};
      if (solid_heat()) out.emplace_back("heat", s.heat);
      out.emplace_back("damaged_fraction", total > 0.0 ? damaged / total : 0.0);
      return out;
    }
    if (!m_.conduction || walls_.empty()) return {};
    std::vector<double> rho, heat(walls_.size(), 0.0);
    densities(c, y, rho);
    const auto mass = masses(c);
    const auto e = y.field(energy_field_);
    const double kappa = m_.conduction->kappa;
    for_images(c, y, [&](std::size_t i, std::size_t j, const Wall& wall, const Vec<D>&, double f) {
      const double Ti = m_.eos.temperature(e[i]), To = image_temperature(wall, m_.eos.temperature(e[j]));
      heat[std::size_t(&wall - walls_.data())] += mass(i) * (-2.0 * kappa * mass(j) * (Ti - To) * f / (rho[i] * rho[j]));
    });
    std::vector<std::pair<std::string, double>> out;
    for (std::size_t k = 0; k < walls_.size(); ++k)
      if (walls_[k].temperature) out.emplace_back("wall_heat_" + std::to_string(k), heat[k]);
    if (const auto layer = heated_layer(m_); layer && layer->hot > layer->cold) {
      double area = 1.0;
      for (int d = 0; d < D; ++d)
        if (d != layer->axis) area *= c.box.length()[d];
      out.emplace_back("nusselt", heat[layer->hot_wall] / (kappa * (layer->hot - layer->cold) / layer->height * area));
    }
    return out;
  }

  /// Density and pressure at every particle, for the frames.
  std::vector<std::pair<std::string, std::vector<double>>> particle_arrays(const Context<D>& c, const State<D>& y) const override {
    std::vector<double> rho, p(y.particles());
    densities(c, y, rho);
    for (std::size_t i = 0; i < p.size(); ++i) p[i] = pressure(y, i, rho[i], m_.eos.thermal() ? y.field(energy_field_)[i] : 0.0);
    std::vector<std::pair<std::string, std::vector<double>>> out;
    if (!m_.continuity) out.emplace_back("density", std::move(rho));
    out.emplace_back("pressure", std::move(p));
    if (m_.solid) {
      std::vector<double> mises(y.particles());
      for (std::size_t i = 0; i < mises.size(); ++i) mises[i] = materials::equivalent_stress<D>(deviator(y, i));
      out.emplace_back("von_mises", std::move(mises));
    }
    return out;
  }

  /// Summation density (Eq. 30a) at every particle, self term included.
  void summation_density(const Context<D>& c, const State<D>& y, std::vector<double>& rho) const {
    const auto mass = masses(c);
    rho.resize(y.particles());
    for (std::size_t i = 0; i < rho.size(); ++i) rho[i] = mass(i) * w_.value(0.0);
    scatter_add(y.particles(), std::span<double>(rho), scratch_, [&](std::size_t begin, std::size_t end, std::span<double> out) {
      if (vector_rows(c)) {
        density_avx2(c, y, begin, end, out.data());
      } else {
        for_pairs_within(c, y, w_.range(), begin, end, [&](std::size_t i, std::size_t j, const Vec<D>&, double r2) {
          const double wij = w_.value(std::sqrt(r2));
          out[i] += mass(j) * wij;
          out[j] += mass(i) * wij;
        });
      }
      for_images(c, y, begin, end, [&](std::size_t i, std::size_t j, const Wall&, const Vec<D>& r, double) { out[i] += mass(j) * w_.value(r.norm()); });
    }, c.neighbours->row_starts(), 1);  // rows (and images) write to i and j > i
  }

 private:
  void densities(const Context<D>& c, const State<D>& y, std::vector<double>& rho) const {
    if (!m_.continuity) return summation_density(c, y, rho);
    const auto f = y.field(density_field_);
    rho.assign(f.begin(), f.end());
  }

  // Monaghan's artificial stress R from the elastic stress over rho^2, s = (p I - S) / rho^2
  // (compression positive): in the frame of its principal axes, -epsilon s_aa where s_aa < 0
  // (tension), else 0 (Gray, Monaghan & Swift 2001); for a fluid -epsilon p / rho^2 I in tension.
  Tensor tension(const Tensor& s) const {
    if (!m_.artificial_stress) return Tensor::Zero();
    const double eps = m_.artificial_stress->epsilon;
    if (!m_.solid) return s(0, 0) < 0.0 ? Tensor(-eps * s) : Tensor::Zero();
    const Eigen::SelfAdjointEigenSolver<Tensor> eig(s);
    const Vec<D> r = (-eps * eig.eigenvalues().array()).max(0.0);
    return eig.eigenvectors() * r.asDiagonal() * eig.eigenvectors().transpose();
  }

  // The solid's deviatoric stress components (a <= b), in the order of its state fields.
  static constexpr std::array<std::pair<int, int>, D*(D + 1) / 2> components() {
    std::array<std::pair<int, int>, D*(D + 1) / 2> c{};
    std::size_t k = 0;
    for (int a = 0; a < D; ++a)
      for (int b = a; b < D; ++b) c[k++] = {a, b};
    return c;
  }
  Tensor deviator(const State<D>& y, std::size_t i) const {
    Tensor S = Tensor::Zero();
    if (!m_.solid) return S;
    for (std::size_t k = 0; k < components().size(); ++k) {
      const auto [a, b] = components()[k];
      S(a, b) = S(b, a) = y.field(stress_field_[k])[i];
    }
    return S;
  }
  void set_deviator(State<D>& y, std::size_t i, const Tensor& S) const {
    for (std::size_t k = 0; k < components().size(); ++k) {
      const auto [a, b] = components()[k];
      y.field(stress_field_[k])[i] = S(a, b);
    }
  }
  // Particle masses: the scene's mass, or each particle's own after rezoning.
  static auto masses(const Context<D>& c) {
    const double* own = c.particles.mass.empty() ? nullptr : c.particles.mass.data();
    return [own, m = c.mass](std::size_t i) { return own ? own[i] : m; };
  }
  // A solid carries heat (per unit mass): the work of the artificial viscosity and stress, and
  // what rezoning's merges dissipate, so that its energy accounting closes.
  bool solid_heat() const { return bool(m_.solid); }
  bool damaged(const State<D>& y, std::size_t i) const { return m_.solid && y.field(damage_field_)[i] > 0.0; }
  // The pressure; a damaged solid carries no tension.
  double pressure(const State<D>& y, std::size_t i, double rho, double e) const {
    const double p = m_.eos.pressure(rho, e);
    return damaged(y, i) ? std::max(p, 0.0) : p;
  }
  // The volumetric energy per unit mass of a damaged particle, e(max(rho, rho_0)).
  double failed_energy(double rho) const { return m_.eos.energy(std::max(rho, m_.eos.zero_pressure_density())); }
  // The elastic stress over rho^2, (p I - S) / rho^2 (compression positive), from p / rho^2.
  Tensor elastic_stress(const State<D>& y, std::size_t i, double p_over_rho2, double rho) const {
    Tensor s = p_over_rho2 * Tensor::Identity();
    if (m_.solid) s -= deviator(y, i) / (rho * rho);
    return s;
  }

  struct SolidEnergies {
    double volumetric = 0.0, shear = 0.0, plastic = 0.0, failure = 0.0, heat = 0.0;
  };
  SolidEnergies solid_energies(const Context<D>& c, const State<D>& y, const std::vector<double>& rho) const {
    SolidEnergies s;
    const auto work = y.field(plastic_work_field_), released = y.field(failure_field_);
    const auto mass = masses(c);
    for (std::size_t i = 0; i < y.particles(); ++i) {
      s.volumetric += mass(i) * (damaged(y, i) ? failed_energy(rho[i]) : m_.eos.energy(rho[i]));
      s.shear += mass(i) * materials::shear_energy_density<D>(*m_.solid, deviator(y, i)) / rho[i];
      s.plastic += mass(i) * work[i];
      s.failure += mass(i) * released[i];
      if (solid_heat()) s.heat += mass(i) * y.field(heat_field_)[i];
    }
    return s;
  }

  // add_rates' pair terms where the stress is the pressure alone (pressure_only(), p_ holding
  // p / rho^2): per pair, with g = grad_i w_ij and P = p_i / rho_i^2 + p_j / rho_j^2, the motion
  // dv_i/dt = -m_j P g, dv_j/dt = +m_i P g (Eq. 32b), and where the model has them the work
  // de_i/dt = m_j P v_ij . g / 2 (and the same for j) and the continuity density drho_i/dt =
  // m_j v_ij . g. The same sums in the same order as the general loop, whose tensor P I has zero
  // off-diagonal terms; a scalar here instead of the 2 x 2 or 3 x 3 tensor products and the
  // per-pair tests of the terms the model lacks (in a 2D fluid at 27 neighbours the general
  // loop took 70% of an evaluation).
  void add_pressure_rates(const Context<D>& c, const State<D>& y, State<D>& dydt) const {
    const std::size_t n = y.particles();
    const auto mass = masses(c);
    const auto v = y.v();
    const double* const p = p_.data();
    const auto offset = [&](std::span<double> part) { return std::size_t(part.data() - dydt.data().data()); };
    const std::size_t at_v = offset(std::span<double>(dydt.v().data(), D * n));
    const bool thermal = m_.eos.thermal(), continuity = m_.continuity;
    const std::size_t at_e = thermal ? offset(dydt.field(energy_field_)) : 0;
    const std::size_t at_rho = continuity ? offset(dydt.field(density_field_)) : 0;
    scatter_add(n, dydt.data(), scratch_, [&](std::size_t begin, std::size_t end, std::span<double> out) {
      double* const a = out.data() + at_v;
      if (vector_rows(c)) return pressure_avx2(c, y, begin, end, a, thermal ? out.data() + at_e : nullptr, continuity ? out.data() + at_rho : nullptr);
      for_pairs(c, y, begin, end, [&](std::size_t i, std::size_t j, const Vec<D>& r, double f) {
        const Vec<D> g = -f * r;  // grad_i w_ij
        const Vec<D> Pg = (p[i] + p[j]) * g;
        const double mi = mass(i), mj = mass(j);
        for (int k = 0; k < D; ++k) {
          a[D * i + std::size_t(k)] += mj * -Pg[k];
          a[D * j + std::size_t(k)] += -mi * -Pg[k];
        }
        if (thermal || continuity) {
          const Vec<D> vij = v.col(Eigen::Index(i)) - v.col(Eigen::Index(j));
          if (thermal) {
            const double work = 0.5 * vij.dot(Pg);
            out[at_e + i] += mj * work;
            out[at_e + j] += mi * work;
          }
          if (continuity) {
            const double drho = vij.dot(g);
            out[at_rho + i] += mj * drho;
            out[at_rho + j] += mi * drho;
          }
        }
      });
    }, c.neighbours->row_starts());
  }

  // The vector pair loops (simd.hpp): a row's partners four at a time, each pair's kernel value
  // or slope computed as the plain loop computes it (the kernel's *_within forms) and zeroed
  // beyond h by a select, i's sums kept in four lanes. Taken where the processor has AVX2, the
  // kernel has those forms (Lucy's) and the list's images are exact; the sums then differ from
  // the plain loop's by their order alone (round-off).
  static constexpr bool vectorisable = requires(const K& k, simd::Double4 r) {
    k.value_within(r);
    k.minus_derivative_over_r_within(r);
  };
  bool vector_rows(const Context<D>& c) const {
    if constexpr (vectorisable) return simd::avx2() && c.neighbours->exact_images();
    return false;
  }
  // The masses of four partners: the scene's mass, or each particle's own after rezoning.
  [[gnu::always_inline]] static simd::Double4 four_masses(const double* own, double m, const std::size_t (&j)[4]) {
    return own ? simd::Double4{own[j[0]], own[j[1]], own[j[2]], own[j[3]]} : simd::Double4{m, m, m, m};
  }

  // summation_density's pair sums for the rows [begin, end), added into rho.
  SPAM_TARGET_AVX2 [[gnu::flatten]] void density_avx2(const Context<D>& c, const State<D>& y, std::size_t begin, std::size_t end,
                                                       double* __restrict rho) const {
    if constexpr (vectorisable) {
      using simd::Double4;
      const double* const own = c.particles.mass.empty() ? nullptr : c.particles.mass.data();
      const double m = c.mass, h = w_.range(), h2 = h * h;
      const K w = w_;
      double mi = m, si = 0.0;  // i's mass; its sums over the partners in lanes and one by one
      Double4 sum = {};
      walk_rows_by_four<D>(
          *c.neighbours, y.x().data(), begin, end,
          [&](std::size_t i) {
            mi = own ? own[i] : m;
            si = 0.0;
            sum = Double4{};
          },
          [&](const std::size_t (&j)[4], const Double4 (&)[D], const Double4& r2) {
            const Double4 wij = r2 < h2 ? w.value_within(simd::sqrt(r2)) : Double4{};
            sum += four_masses(own, m, j) * wij;
            for (int l = 0; l < 4; ++l) rho[j[l]] += mi * wij[l];
          },
          [&](std::size_t j, const double (&)[D], double r2) {
            if (r2 >= h2) return;
            const double wij = w.value_within(std::sqrt(r2));
            si += (own ? own[j] : m) * wij;
            rho[j] += mi * wij;
          },
          [&](std::size_t i) { rho[i] += simd::sum(sum) + si; });
    }
  }

  // add_pressure_rates' pair terms for the rows [begin, end): accelerations into a, and the work
  // into de and the continuity density into drho where those are not null.
  SPAM_TARGET_AVX2 [[gnu::flatten]] void pressure_avx2(const Context<D>& c, const State<D>& y, std::size_t begin, std::size_t end, double* __restrict a,
                                                        double* __restrict de, double* __restrict drho) const {
    if constexpr (vectorisable) {
      using simd::Double4;
      const double* __restrict v = y.v().data();
      const double* __restrict p = p_.data();
      const double* const own = c.particles.mass.empty() ? nullptr : c.particles.mass.data();
      const double m = c.mass, h = w_.range(), h2 = h * h;
      const bool moving = de || drho;  // the velocities are read
      const K w = w_;
      // Particle i's mass, p / rho^2 and velocity; its sums over the partners in lanes (ai, ei,
      // rhoi) and one by one (sa, se, srho).
      double mi = m, pi = 0.0, vi[D] = {}, sa[D] = {}, se = 0.0, srho = 0.0;
      Double4 ai[D] = {}, ei = {}, rhoi = {};
      walk_rows_by_four<D>(
          *c.neighbours, y.x().data(), begin, end,
          [&](std::size_t i) {
            mi = own ? own[i] : m;
            pi = p[i];
            for (int k = 0; k < D; ++k) {
              vi[k] = v[D * i + std::size_t(k)];
              sa[k] = 0.0;
              ai[k] = Double4{};
            }
            se = srho = 0.0;
            ei = rhoi = Double4{};
          },
          [&](const std::size_t (&j)[4], const Double4 (&r)[D], const Double4& r2) {
            const Double4 f = r2 < h2 ? w.minus_derivative_over_r_within(simd::sqrt(r2)) : Double4{};
            const Double4 mj = four_masses(own, m, j), P = pi + Double4{p[j[0]], p[j[1]], p[j[2]], p[j[3]]};
            Double4 g[D], Pg[D], aj[D];
            for (int k = 0; k < D; ++k) {
              g[k] = -f * r[k];
              Pg[k] = P * g[k];
              ai[k] += mj * -Pg[k];
              aj[k] = mi * -Pg[k];  // what j's acceleration loses
            }
            if constexpr (D == 2) {
              double* const at[4] = {a + 2 * j[0], a + 2 * j[1], a + 2 * j[2], a + 2 * j[3]};
              simd::subtract_pairs(at, aj[0], aj[1]);
            } else {
              for (int k = 0; k < D; ++k)
                for (int l = 0; l < 4; ++l) a[D * j[l] + std::size_t(k)] -= aj[k][l];
            }
            if (!moving) return;
            Double4 vij[D];
            if constexpr (D == 2) {
              const double* const at[4] = {v + 2 * j[0], v + 2 * j[1], v + 2 * j[2], v + 2 * j[3]};
              Double4 vj[2];
              simd::load_pairs(at, vj[0], vj[1]);
              for (int k = 0; k < D; ++k) vij[k] = vi[k] - vj[k];
            } else {
              for (int k = 0; k < D; ++k) vij[k] = vi[k] - Double4{v[D * j[0] + k], v[D * j[1] + k], v[D * j[2] + k], v[D * j[3] + k]};
            }
            if (de) {
              Double4 dot = vij[0] * Pg[0];
              for (int k = 1; k < D; ++k) dot += vij[k] * Pg[k];
              const Double4 work = 0.5 * dot;
              ei += mj * work;
              for (int l = 0; l < 4; ++l) de[j[l]] += mi * work[l];
            }
            if (drho) {
              Double4 dot = vij[0] * g[0];
              for (int k = 1; k < D; ++k) dot += vij[k] * g[k];
              rhoi += mj * dot;
              for (int l = 0; l < 4; ++l) drho[j[l]] += mi * dot[l];
            }
          },
          [&](std::size_t j, const double (&r)[D], double r2) {
            if (r2 >= h2) return;
            const double f = w.minus_derivative_over_r_within(std::sqrt(r2)), mj = own ? own[j] : m, P = pi + p[j];
            double g[D], Pg[D], dot_work = 0.0, dot_rho = 0.0;
            for (int k = 0; k < D; ++k) {
              g[k] = -f * r[k];
              Pg[k] = P * g[k];
              sa[k] += mj * -Pg[k];
              a[D * j + std::size_t(k)] += -mi * -Pg[k];
              const double vk = vi[k] - v[D * j + std::size_t(k)];
              dot_work += vk * Pg[k];
              dot_rho += vk * g[k];
            }
            if (de) {
              se += mj * (0.5 * dot_work);
              de[j] += mi * (0.5 * dot_work);
            }
            if (drho) {
              srho += mj * dot_rho;
              drho[j] += mi * dot_rho;
            }
          },
          [&](std::size_t i) {
            for (int k = 0; k < D; ++k) a[D * i + std::size_t(k)] += simd::sum(ai[k]) + sa[k];
            if (de) de[i] += simd::sum(ei) + se;
            if (drho) drho[i] += simd::sum(rhoi) + srho;
          });
    }
  }

  // Monaghan's Pi_ij for an approaching pair (v_ij . r_ij < 0), else 0.
  double artificial(double c2i, double c2j, double rhoi, double rhoj, const Vec<D>& r, const Vec<D>& vij, double h) const {
    const double vr = vij.dot(r);
    if (vr >= 0.0) return 0.0;
    const auto& av = *m_.artificial;
    const double mu = h * vr / (r.squaredNorm() + av.epsilon * h * h);
    const double cij = 0.5 * (std::sqrt(c2i) + std::sqrt(c2j)), rhoij = 0.5 * (rhoi + rhoj);
    return (-av.alpha * cij * mu + av.beta * mu * mu) / rhoij;
  }

  // The stress over rho^2 from the elastic part and the velocity gradient: P = p I - S - viscous stress.
  Tensor stress(const Tensor& elastic, double rho, const Tensor& G) const {
    Tensor S = elastic;
    if (!m_.viscosity) return S;
    const double div = G.trace();
    const Tensor shear = G + G.transpose() - (2.0 / D) * div * Tensor::Identity();
    return S - (m_.viscosity->shear * shear + m_.viscosity->bulk * div * Tensor::Identity()) / (rho * rho);
  }

  struct Wall {
    Vec<D> n = Vec<D>::Zero(), u = Vec<D>::Zero();
    double offset = 0.0;
    Tensor R = Tensor::Identity();  // the reflection I - 2 n n^T
    bool no_slip = true;
    std::optional<double> temperature;
  };
  Vec<D> image_position(const Wall& w, const Vec<D>& x) const { return x - 2.0 * (w.n.dot(x) - w.offset) * w.n; }
  Vec<D> image_velocity(const Wall& w, const Vec<D>& v) const {
    if (w.no_slip) return 2.0 * w.u - v;
    return v - 2.0 * (v - w.u).dot(w.n) * w.n;
  }
  double image_temperature(const Wall& w, double T) const { return w.temperature ? 2.0 * *w.temperature - T : T; }
  // The image's velocity gradient: v'(x') = 2u - v(R x') for no-slip, R v(R x') for free slip.
  Tensor image_gradient(const Wall& w, const Tensor& G) const { return w.no_slip ? Tensor(-w.R * G) : Tensor(w.R * G * w.R); }

  // f(i, j, wall, r = x_i - x_j', -(dw/dr)/r) for every image j' of a particle j (i itself
  // included) closer than h to i. An image is never nearer to i than j itself, so i's listed
  // neighbours (both ways), and i, are the only candidates.
  template <class F>
  void for_images(const Context<D>& c, const State<D>& y, F&& f) const {
    for_images(c, y, 0, y.particles(), std::forward<F>(f));
  }
  // The same for the particles i in [begin, end) and their listed neighbours j > i (a chunk of
  // the whole: the chunks of a partition of the particles visit every image once).
  template <class F>
  void for_images(const Context<D>& c, const State<D>& y, std::size_t begin, std::size_t end, F&& f) const {
    if (walls_.empty()) return;
    const auto x = y.x();
    const double h = w_.range(), h2 = h * h;
    const auto visit = [&](std::size_t i, std::size_t j) {
      for (const Wall& wall : walls_) {
        const Vec<D> xj = x.col(Eigen::Index(j));
        if (wall.n.dot(xj) - wall.offset >= h) continue;  // its image is at least h from the fluid
        const Vec<D> r = c.box.minimum_image(Vec<D>(x.col(Eigen::Index(i)) - image_position(wall, xj)));
        const double r2 = r.squaredNorm();
        if (r2 < h2) f(i, j, wall, r, w_.minus_derivative_over_r(std::sqrt(r2)));
      }
    };
    for (std::size_t i = begin; i < end; ++i) {
      visit(i, i);
      for (const std::uint32_t j : c.neighbours->neighbours(i)) {
        visit(i, j);
        visit(j, i);
      }
    }
  }

  // f(i, j, r = x_i - x_j, -(dw/dr)/r) for every listed pair closer than h with i in [begin, end).
  template <class F>
  void for_pairs(const Context<D>& c, const State<D>& y, std::size_t begin, std::size_t end, F&& f) const {
    for_pairs_within(c, y, w_.range(), begin, end, [&](std::size_t i, std::size_t j, const Vec<D>& r, double r2) {
      f(i, j, r, w_.minus_derivative_over_r(std::sqrt(r2)));
    });
  }

  K w_;
  FluidModel m_;
  std::vector<Wall> walls_;
  Vec<D> g_ = Vec<D>::Zero();
  double w_spacing_ = 1.0;  // w(spacing), for the artificial stress
  std::size_t density_field_ = 0, energy_field_ = 0;
  std::array<std::size_t, D*(D + 1) / 2> stress_field_{};
  std::size_t plastic_strain_field_ = 0, plastic_work_field_ = 0, failure_field_ = 0, damage_field_ = 0, heat_field_ = 0;
  // Scratch of the last evaluation.
  mutable std::vector<double> rho_, c2_, p_;
  mutable std::vector<char> tensile_;
  mutable std::vector<Tensor> s_, gradv_, R_;
  mutable ScatterScratch scratch_;
};

}  // namespace spam::sph
