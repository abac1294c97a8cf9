#pragma once
// The SPAM continuum equations (the paper's Sec. VIII) as one term over the shared neighbour
// list, templated on the kernel K so that the pair loops inline it. The term composes the
// physical pieces, each in a file of its own: the model (model.hpp), mirror walls (mirrors.hpp),
// the summation density (density.hpp), the pressure-only loop (pressure.hpp), viscosity
// (viscosity.hpp), heat (heat.hpp), Monaghan's artificial terms (artificial.hpp), density
// diffusion (diffusion.hpp) and the solid (solid.hpp). Per particle i, with
// grad_i w_ij the kernel gradient at x_i - x_j and v_ij = v_i - v_j:
//
//   density     rho_i = sum_j m w_ij, self term included (summation, Eq. 30a), or
//               drho_i/dt = sum_j m v_ij . grad_i w_ij (continuity, Eq. 31b), with delta-SPH's
//               density diffusion if set (diffusion.hpp);
//   gradients   (grad v)_i = sum_j m (v_j - v_i) grad_i w_ij / rho_i (only with the tensor form
//               of viscosity, or a solid);
//   stress      P_i = p(rho_i, e_i) I - eta (grad v + grad v^T - (2/D) div v I) - zeta div v I
//               (viscosity's tensor form; its pair form adds a pair sum on v_ij to the motion
//               and its heating to the energy instead: viscosity.hpp);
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
//   shifting    dx_i/dt += -A h_s U grad C_i, down the gradient of the particle
//               concentration (Lind et al. 2012; shifting.hpp), and where the case asks, the
//               continuity density of the shifted motion;
//   walls       boundary particles (groups of the case) carry the pressure, density and no-slip
//               velocity that their fluid neighbours extrapolate into them (Adami et al. 2012;
//               boundary.hpp), act on the fluid as fluid particles would, and get no rates;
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
#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <utility>
#include <type_traits>
#include <vector>

#include "spam/core/parallel.hpp"
#include "spam/core/term.hpp"
#include "spam/sph/artificial.hpp"
#include "spam/sph/boundary.hpp"
#include "spam/sph/density.hpp"
#include "spam/sph/diffusion.hpp"
#include "spam/sph/heat.hpp"
#include "spam/sph/liquid.hpp"
#include "spam/sph/mirrors.hpp"
#include "spam/sph/model.hpp"
#include "spam/sph/pairs.hpp"
#include "spam/sph/pressure.hpp"
#include "spam/sph/shifting.hpp"
#include "spam/sph/solid.hpp"
#include "spam/sph/viscosity.hpp"

namespace spam::sph {

template <int D, class K>
class Fluid final : public Term<D>, public Continuum<D> {
 public:
  using Tensor = Eigen::Matrix<double, D, D>;

  Fluid(K kernel, FluidModel model) : w_(kernel), m_(std::move(model)) {
    mirrors_ = make_mirrors<D>(m_.mirrors);
    for (std::size_t a = 0; a < m_.gravity.size(); ++a) g_[Eigen::Index(a)] = m_.gravity[a];
    if (m_.artificial_stress) w_spacing_ = w_.value(m_.artificial_stress->spacing);
    if (m_.shifting) shift_weight_.emplace(w_, *m_.shifting);
    if (m_.viscosity && m_.viscosity_form == ViscosityForm::pair) pair_viscosity_.emplace(*m_.viscosity);
    phases_ = Phases({m_.eos, m_.start_density, m_.solid}, m_.materials, m_.material_of_group);
    solid_ = phases_.any_solid();
  }

  std::string_view name() const override { return "spam"; }
  Vec<D> field_acceleration() const override { return g_; }
  double cutoff() const override { return w_.range(); }

  TermTraits traits() const override {
    const bool dissipative = m_.viscosity || m_.conduction || m_.artificial;
    TermTraits t;
    t.velocity_dependent = dissipative || m_.continuity || m_.eos.thermal() || m_.xsph || m_.shifting || solid_;
    t.projects = solid_;
    t.unequal_masses = true;
    t.interparticle = true;
    t.distributed = true;  // its pair sums completed between the passes (complete_pair_sums), its sums over the own particles
    t.changes_dxdt = m_.xsph || m_.shifting;
    // The artificial stress depends on the positions alone, but derives from no potential.
    t.conservative = !t.velocity_dependent && !m_.artificial_stress;
    return t;
  }

  StateLayout variables() const override {
    StateLayout l;
    if (m_.continuity) l.fields.push_back("density");
    if (m_.eos.thermal()) l.fields.push_back("energy");
    if (solid_)
      for (std::string& f : SolidFields<D>::names()) l.fields.push_back(std::move(f));
    return l;
  }
  void bind(const State<D>& y) override {
    if (m_.continuity) density_field_ = y.field_index("density");
    if (m_.eos.thermal()) energy_field_ = y.field_index("energy");
    if (solid_) solid_fields_.bind(y);
  }
  /// A continuity density starts from the summation density of the initial positions, or from
  /// the model's start_density (a solid's free surface then starts at its bulk density), unless
  /// the case's initial conditions gave it (a hydrostatic start). With several materials each
  /// particle starts from its material's start density, by default its rest density.
  void prepare(const Context<D>& c, State<D>& y, const std::vector<std::string>& given) const override {
    if (!m_.continuity || std::find(given.begin(), given.end(), "density") != given.end()) return;
    auto f = y.field(density_field_);
    if (phases_.several()) {
      phases_.assign(c);
      for (std::size_t i = 0; i < f.size(); ++i) f[i] = phases_.start_density(i);
      return;
    }
    if (m_.start_density) return std::fill(f.begin(), f.end(), *m_.start_density);
    std::vector<double> rho;
    summation_density(c, y, rho);
    std::copy(rho.begin(), rho.end(), f.begin());
  }

  void add_rates(const Context<D>& c, const State<D>& y, State<D>& dydt) const override {
    const std::size_t n = y.particles();
    const auto mass = masses(c);
    densities(c, y, rho_);
    phases_.assign(c);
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
      if (m_.artificial || m_.density_diffusion) c2_[i] = eos(i).sound_speed2(rho_[i], ei);  // only these read it
    });
    if (m_.boundary) {
      wall_p_.resize(n);
      for (std::size_t i = 0; i < n; ++i) wall_p_[i] = p_[i] * rho_[i] * rho_[i];
      boundary_values(c, y, rho_, wall_p_);
      for (std::size_t i = 0; i < n; ++i)
        if (wall_[i]) p_[i] = wall_p_[i] / (rho_[i] * rho_[i]);
      if (m_.artificial || m_.density_diffusion)
        for (std::size_t i = 0; i < n; ++i)
          if (wall_[i]) c2_[i] = eos(i).sound_speed2(rho_[i], 0.0);
    }
    const RateOffsets at = rate_offsets(dydt, thermal_field(), continuity_field(), solid_ ? std::optional(solid_fields_.heat()) : std::nullopt);
    if (pressure_only()) {
      // The sound speeds for the run's CFL check after every step (evaluated_signal_rate): for an
      // adaptive step as in the general loop, else from the pressures at hand (no powers taken).
      if (track_signal_) {
        parallel_for(n, [&](std::size_t i) { c2_[i] = eos(i).sound_speed2(rho_[i], e.empty() ? 0.0 : e[i]); });
        signal_ = fastest_signal(rho_, c2_, v, false);
      } else {
        signal_ = {fastest_signal_at_pressures(v), -1};
      }
      add_pressure_rates(w_, c, y, p_, at, dydt, scratch_);
      add_gravity(c, dydt);
      return;
    }
    // The general loop's sound speeds, for the same check.
    if (!m_.artificial && !m_.density_diffusion)
      parallel_for(n, [&](std::size_t i) { c2_[i] = eos(i).sound_speed2(rho_[i], e.empty() ? 0.0 : e[i]); });
    signal_ = fastest_signal(rho_, c2_, v, false);
    s_.resize(n);
    if (tensor_viscosity() || solid_)
      velocity_gradients(w_, mirrors_, c, y, rho_, gradv_, scratch_, phases_.several());
    else
      gradv_.assign(n, Tensor::Zero());
    R_.resize(n);
    tensile_.resize(n);
    parallel_for(n, [&](std::size_t i) {
      const Tensor elastic = elastic_stress(y, i, p_[i], rho_[i]);
      s_[i] = stress(elastic, rho_[i], gradv_[i]);
      R_[i] = artificial_tension<D>(m_.artificial_stress, solid_of(i) != nullptr, elastic);
      tensile_[i] = !R_[i].isZero(0.0);
    });

    const std::size_t at_v = at.v, at_e = at.energy.value_or(0), at_rho = at.density.value_or(0), at_heat = at.heat.value_or(0);
    const double h = w_.range();
    // The interaction of i with a partner (a real particle j, or an image of one): stress over
    // rho^2, temperature, velocity, density and sound speed of the partner. Returns what i gets
    // per unit mass of the partner; a real partner gets the opposite (or, for the symmetric
    // parts, the same) per unit mass of i.
    struct Effect {
      Vec<D> accel, drift;
      double work, heat, drho, remedy;
      double diffusion = 0.0;  // delta-SPH's psi: per unit volume of the partner
      Vec<D> shift = Vec<D>::Zero();  // the shifting's weighted grad_i w: the same
    };
    const double kappa = m_.conduction ? m_.conduction->kappa : 0.0;
    // Shifting down the concentration gradient: pair by pair here, or in a pass of its own after
    // the loop, with a free-surface threshold or with the continuity of the shift (shifting.hpp).
    if (m_.shifting) shift_scales(*m_.shifting, w_.range(), c, y, shift_scale_);
    const bool pair_shifting = m_.shifting && !m_.shifting->surface && !m_.shifting->correct_density;
    const bool walled = bool(m_.boundary), several = phases_.several();
    // v_o is the partner's velocity in the viscous terms, u_o in the continuity density and XSPH:
    // the same but for a wall particle, whose no-slip velocity v~ is not its own (boundary.hpp).
    // s_i and s_o are the two stresses over rho^2: tensors, or where every particle's stress is
    // its pressure (isotropic_stress) the scalars p / rho^2, which give the same sums with a
    // quarter of the products.
    const auto interact = [&](std::size_t i, const auto& s_i, const auto& s_o, double T_o, const Vec<D>& v_o, const Vec<D>& u_o, double rho_o,
                              double c2_o, const Tensor& R_o, bool tensile_o, double e_o, double p_o, const Vec<D>& r,
                              double f) __attribute__((always_inline)) {
      const Vec<D> g = -f * r;  // grad_i w(x_i - x_o)
      const Vec<D> vio = v.col(Eigen::Index(i)) - v_o, uio = v.col(Eigen::Index(i)) - u_o;
      using Stress = std::decay_t<decltype(s_o)>;
      // (P_i + P_o) / (rho_i rho_o) between several materials (phases.hpp), else the sum of the two.
      Stress A = several ? Stress(s_i * (rho_[i] / rho_o) + s_o * (rho_o / rho_[i])) : Stress(s_i + s_o);
      double remedy = 0.0;  // the work of the artificial viscosity and stress, for a solid's heat
      if constexpr (std::is_same_v<Stress, double>) {
        if (m_.artificial) A += monaghan_viscosity<D>(*m_.artificial, c2_[i], c2_o, rho_[i], rho_o, r, vio, h);  // (no artificial stress here)
      } else if (m_.artificial || m_.artificial_stress) {
        Tensor X = Tensor::Zero();
        if (m_.artificial) X.diagonal().array() += monaghan_viscosity<D>(*m_.artificial, c2_[i], c2_o, rho_[i], rho_o, r, vio, h);
        if (m_.artificial_stress && (tensile_[i] || tensile_o))
          X += (R_[i] + R_o) * std::pow(w_.value(r.norm()) / w_spacing_, m_.artificial_stress->exponent);
        A += X;
        if (solid_) remedy = 0.5 * vio.dot(X * g);
      }
      const Vec<D> Ag = A * g;
      double heat = kappa > 0.0 ? brookshaw_heat(kappa, T(i), T_o, f, rho_[i], rho_o) : 0.0;
      if (m_.artificial_conductivity)
        heat += artificial_conduction(*m_.artificial_conductivity, e[i], e_o, p_[i] * rho_[i] * rho_[i], p_o * rho_o * rho_o, rho_[i], rho_o, r.norm(), f);
      Effect out{-Ag, Vec<D>::Zero(), 0.5 * vio.dot(Ag), heat, uio.dot(g), remedy};
      if (pair_viscosity_) {
        const Vec<D> a = pair_viscosity_->acceleration(r, vio, f, rho_[i], rho_o);
        out.accel += a;
        out.work -= 0.5 * vio.dot(a);  // the pair's share of the heating, >= 0
      }
      if (m_.xsph) {
        const double mean = m_.xsph->geometric ? std::sqrt(rho_[i] * rho_o) : 0.5 * (rho_[i] + rho_o);
        out.drift = -(m_.xsph->epsilon * w_.value(r.norm()) / mean) * uio;
      }
      if (m_.density_diffusion) out.diffusion = density_diffusion<D>(*m_.density_diffusion, rho_[i], rho_o, c2_[i], c2_o, r, f, h, phases_.c0(i), g_);
      if (pair_shifting) out.shift = (*shift_weight_)(w_.value(r.norm())) * g;
      return out;
    };
    // A liquid's real pairs on the vector path (liquid.hpp), where the model has nothing else in them.
    const bool vector_liquid = liquid_rows(c, at_heat), scalar_stress = isotropic_stress();
    const Tensor no_tension = Tensor::Zero();
    LiquidPairs<D> liquid_pairs;
    if (vector_liquid) {
      if (m_.artificial) {
        cs_.resize(n);
        parallel_for(n, [&](std::size_t i) { cs_[i] = std::sqrt(c2_[i]); });
      }
      liquid_pairs = {p_.data(), rho_.data(), c2_.data(), cs_.data(), m_.artificial, m_.density_diffusion, phases_.rest_sound_speeds()[0], g_};
      if (several) liquid_pairs.material = phases_.materials_of_particles(), liquid_pairs.c0_of = phases_.rest_sound_speeds();
      liquid_pairs.viscosity = pair_viscosity_, liquid_pairs.xsph = m_.xsph;
      if (pair_shifting) liquid_pairs.shift = shift_weight_, liquid_pairs.shift_scale = shift_scale_.data();
      if (walled && n > 0) {
        static_assert(sizeof(Vec<D>) == D * sizeof(double), "the no-slip velocities are read as a plain array of doubles");
        liquid_pairs.wall = wall_.data(), liquid_pairs.u = wall_velocity_.front().data();
      }
    }
    scatter_add(n, dydt.data(), scratch_, [&](std::size_t begin, std::size_t end, std::span<double> out) {
      ColumnsMap<D> a(out.data() + at_v, D, Eigen::Index(n)), dx(out.data(), D, Eigen::Index(n));
      // i's share of the effect x, whose partner has mass mp and density rhop; sign -1 for the
      // partner's share.
      const auto apply = [&](std::size_t i, const Effect& x, double sign, double mp, double rhop) __attribute__((always_inline)) {
        a.col(Eigen::Index(i)) += (sign * mp) * x.accel;
        if (m_.eos.thermal()) out[at_e + i] += mp * (x.work + sign * x.heat);
        if (m_.continuity) out[at_rho + i] += several ? mp / rhop * rho_[i] * x.drho : mp * x.drho;  // rho_i V_o between materials
        if (m_.density_diffusion) out[at_rho + i] += sign * mp / rhop * x.diffusion;
        if (at_heat) out[at_heat + i] += mp * x.remedy;
        if (m_.xsph) dx.col(Eigen::Index(i)) += (sign * mp) * x.drift;
        if (pair_shifting) dx.col(Eigen::Index(i)) -= (sign * shift_scale_[i] * mp / rhop) * x.shift;
      };
      // What the partner o is to the particle `self` (both real): its fields, and for a wall its
      // no-slip velocity in the viscous terms; the stresses as scalars where `isotropic` says.
      const auto with = [&](auto isotropic, std::size_t self, std::size_t o, const Vec<D>& r, double f) __attribute__((always_inline)) {
        const Vec<D> u = v.col(Eigen::Index(o));
        const double T_o = kappa > 0.0 ? T(o) : 0.0, e_o = e.empty() ? 0.0 : e[o];
        const Vec<D>& v_o = walled ? wall_velocity_[o] : u;
        if constexpr (decltype(isotropic)::value) return interact(self, p_[self], p_[o], T_o, v_o, u, rho_[o], c2_[o], R_[o], tensile_[o], e_o, p_[o], r, f);
        else return interact(self, s_[self], s_[o], T_o, v_o, u, rho_[o], c2_[o], R_[o], tensile_[o], e_o, p_[o], r, f);
      };
      const auto pairs = [&](auto isotropic) {
        for_kernel_pairs(w_, c, y, begin, end, [&](std::size_t i, std::size_t j, const Vec<D>& r, double f) {
          if (walled && (wall_[i] || wall_[j])) {
            // A wall particle acts on its fluid neighbour alone, and not through density diffusion.
            if (wall_[i] && wall_[j]) return;
            const std::size_t liquid = wall_[i] ? j : i, o = wall_[i] ? i : j;
            Effect x = with(isotropic, liquid, o, wall_[i] ? Vec<D>(-r) : r, f);
            x.diffusion = 0.0;
            apply(liquid, x, 1.0, mass(o), rho_[o]);
            return;
          }
          Effect x = with(isotropic, i, j, r, f);
          if (m_.density_diffusion && !phases_.diffuse(i, j)) x.diffusion = 0.0;
          apply(i, x, 1.0, mass(j), rho_[j]);
          apply(j, x, -1.0, mass(i), rho_[i]);
        });
      };
      if (vector_liquid)
        detail::liquid_avx2(w_, c, y, liquid_pairs, begin, end, a.data(), m_.continuity ? out.data() + at_rho : nullptr, dx.data());
      else if (scalar_stress)
        pairs(std::true_type{});
      else
        pairs(std::false_type{});
      // An image at a wall temperature has the mirrored temperature T' = 2 T_w - T in its
      // pressure too (taken as 0 where that is negative), so that the pressure continues through
      // the wall as the temperature does: a hydrostatic gradient, which the walls must hold
      // against gravity, is then the same at the wall as in the bulk. Other images under gravity
      // take the hydrostatic pressure of their depth beyond the wall (mirrors.hpp).
      for_images(w_, mirrors_, c, y, begin, end, [&](std::size_t i, std::size_t j, const auto& image, const Vec<D>& r, double f) {
        if (walled && (wall_[i] || wall_[j])) return;  // no images of wall particles, none for them
        double p_o = p_[j], c2_o = c2_[j], e_o = e.empty() ? 0.0 : e[j];
        if (image.heated()) {
          e_o = m_.eos.energy_at(std::max(0.0, image.temperature(T(j))));
          p_o = m_.eos.pressure(rho_[j], e_o) / (rho_[j] * rho_[j]);
          c2_o = m_.eos.sound_speed2(rho_[j], e_o);
        } else if (!m_.gravity.empty()) {
          p_o += image.head(y.x().col(Eigen::Index(j)), g_) / rho_[j];
        }
        const double T_o = kappa > 0.0 ? image.temperature(T(j)) : 0.0;
        const Vec<D> u_o = image.velocity(v.col(Eigen::Index(j)));
        Effect x = [&] {
          // An isotropic stress is its own reflection, R (p I) R = p I: the scalars, as for the
          // real pairs. Otherwise the image's elastic stress is the reflection R s R of j's.
          if (scalar_stress) return interact(i, p_[i], p_o, T_o, u_o, u_o, rho_[j], c2_o, no_tension, false, e_o, p_o, r, f);
          const Tensor elastic_o = image.R * elastic_stress(y, j, p_o, rho_[j]) * image.R;
          const Tensor s_o = stress(elastic_o, rho_[j], image.gradient(gradv_[j]));
          const Tensor R_o = artificial_tension<D>(m_.artificial_stress, solid_of(j) != nullptr, elastic_o);
          return interact(i, s_[i], s_o, T_o, u_o, u_o, rho_[j], c2_o, R_o, !R_o.isZero(0.0), e_o, p_o, r, f);
        }();
        if (m_.density_diffusion && m_.density_diffusion->hydrostatic && !m_.gravity.empty()) {
          // The image's density is that of its depth (as its pressure), so that its diffusion
          // with i is that of j's hydrostatic column continued through the wall.
          const double rho_o = rho_[j] * (1.0 + image.head(y.x().col(Eigen::Index(j)), g_) / c2_[j]);
          x.diffusion = density_diffusion<D>(*m_.density_diffusion, rho_[i], rho_o, c2_[i], c2_[j], r, f, h, phases_.c0(i), g_);
        }
        if (m_.density_diffusion && !phases_.diffuse(i, j)) x.diffusion = 0.0;
        apply(i, x, 1.0, mass(j), rho_[j]);
      });
    }, c.neighbours->row_starts());
    if (m_.shifting && !pair_shifting) {
      // The shift from its own pass: at a free surface, or with the continuity of the shift.
      shift_drifts(w_, mirrors_, *m_.shifting, c, y, rho_, shift_scale_, shift_drift_, shift_sums_, shift_scratch_);
      auto dx = dydt.x();
      parallel_for(c.owned_count(), [&](std::size_t i) { dx.col(Eigen::Index(i)) += Eigen::Map<const Vec<D>>(shift_drift_.data() + D * i); });  // (a ghost's drift is its owner's)
      if (m_.shifting->correct_density) {
        if (walled)
          for (std::size_t i = 0; i < n; ++i)
            if (wall_[i]) std::fill_n(shift_drift_.begin() + std::ptrdiff_t(D * i), D, 0.0);
        add_shift_divergence(w_, mirrors_, c, y, rho_, several, shift_drift_, dydt.field(density_field_), shift_scratch_);
      }
    }
    add_gravity(c, dydt);
    if (solid_) solid_fields_.add_rates([&](std::size_t i) { return solid_of(i); }, y, gradv_, c.owned_count(), dydt);
    if (walled) {
      // Wall particles get no rates from the fluid: they move as their own terms say (fixed,
      // moving), and their density is the extrapolated one.
      auto dx = dydt.x();
      auto dv = dydt.v();
      const std::span<double> drho = m_.continuity ? dydt.field(density_field_) : std::span<double>{};
      for (std::size_t i = 0; i < n; ++i) {
        if (!wall_[i]) continue;
        dx.col(Eigen::Index(i)) = v.col(Eigen::Index(i));
        dv.col(Eigen::Index(i)).setZero();
        if (!drho.empty()) drho[i] = 0.0;
      }
    }
  }

  /// Whether the stress is the pressure alone and the fluid has no walls: no viscosity, heat
  /// conduction, artificial viscosity or stress, XSPH, shifting, wall particles or solid.
  /// add_rates then takes the pair loop of add_pressure_rates (pressure.hpp), the general one's
  /// terms with the stress a scalar.
  bool pressure_only() const {
    return !m_.viscosity && !m_.conduction && !m_.artificial && !m_.artificial_conductivity && !m_.artificial_stress && !m_.xsph &&
           !m_.shifting && !m_.boundary && !solid_ && !m_.density_diffusion && mirrors_.empty() && !phases_.several();
  }

  /// The solid's radial return onto the yield surface, then its failure test, after each step
  /// (solid.hpp).
  bool after_step(const Context<D>& c, State<D>& y) const override {
    if (!solid_) return false;
    std::vector<double> rho;
    densities(c, y, rho);
    phases_.assign(c);
    solid_fields_.return_to_yield([&](std::size_t i) { return solid_of(i); }, [&](std::size_t i) -> const materials::EquationOfState& { return eos(i); },
                                  rho, [&](std::size_t i, double r) { return failed_energy(i, r); }, y);
    return true;
  }

  /// Barotropic: sum_i m e(rho_i) (Eq. 43); with the energy equation: the internal energy sum_i m
  /// e_i; with gravity, plus -sum_i m g.x_i.
  double potential_energy(const Context<D>& c, const State<D>& y) const override {
    const auto mass = masses(c);
    double u = 0.0;
    std::vector<char> walls;
    if (m_.boundary) mark_walls(c, *m_.boundary, walls);
    const std::size_t n = c.owned_count();
    if (!m_.gravity.empty())
      for (std::size_t i = 0; i < n; ++i)
        if (walls.empty() || !walls[i]) u -= mass(i) * g_.dot(y.x().col(Eigen::Index(i)));
    if (m_.eos.thermal()) {
      const auto e = y.field(energy_field_);
      for (std::size_t i = 0; i < n; ++i) u += mass(i) * e[i];
      return u;
    }
    std::vector<double> rho;
    densities(c, y, rho);
    phases_.assign(c);
    if (!solid_) {
      for (std::size_t i = 0; i < n; ++i)
        if (walls.empty() || !walls[i]) u += mass(i) * eos(i).energy(rho[i]);
      return u;
    }
    const auto s = solid_energies(c, y, rho);
    return u + s.volumetric + s.shear + s.plastic + s.failure + s.heat;
  }

  bool continuity_density() const override { return m_.continuity; }
  double stored_energy(const State<D>& y, std::size_t i) const override {
    if (m_.eos.thermal()) return 0.0;
    const double rho = y.field(density_field_)[i];
    double e = damaged(y, i) ? failed_energy(i, rho) : eos(i).energy(rho);
    if (const materials::ElasticPlastic* solid = solid_of(i)) e += materials::shear_energy_density<D>(*solid, solid_fields_.deviator(y, i)) / rho;
    return e;
  }
  std::size_t material_count() const override { return phases_.count(); }
  std::optional<std::size_t> heat_field() const override {
    if (solid_) return solid_fields_.heat();
    if (m_.eos.thermal()) return energy_field_;
    return std::nullopt;
  }

  /// The fastest signal over the kernel range, max_i (c_i + |v_i|) / h: the CFL estimate.
  std::pair<double, long> signal_rate(const Context<D>& c, const State<D>& y) const override {
    std::vector<double> rho, c2(y.particles());
    densities(c, y, rho);
    phases_.assign(c);
    for (std::size_t i = 0; i < y.particles(); ++i) c2[i] = eos(i).sound_speed2(rho[i], m_.eos.thermal() ? y.field(energy_field_)[i] : 0.0);
    return fastest_signal(rho, c2, y.v(), true);
  }
  /// The same at the last evaluation, without the particle (-1): the run asks signal_rate for it
  /// when it stops.
  std::pair<double, long> evaluated_signal_rate() const override { return signal_; }
  /// For an adaptive step: the kernel range, the last evaluation's signal rate, and the fastest
  /// diffusion, max(nu, D_T) / h^2 at the lowest density, nu the kinematic viscosity of the
  /// faster of the shear and the longitudinal (compression) mode, max(eta, zeta + 2 eta (1 -
  /// 1/D)) / rho, D_T = kappa (gamma - 1) / rho the ideal gas's thermal diffusivity (c_v = 1 /
  /// (gamma - 1) in k = m = 1).
  StepLimits step_limits() const override {
    const double h = w_.range();
    StepLimits l{h, signal_.first, 0.0};
    if (rho_.empty()) return l;
    double diffusivity = 0.0;  // times rho
    if (m_.viscosity) diffusivity = std::max(m_.viscosity->shear, m_.viscosity->bulk + 2.0 * m_.viscosity->shear * (1.0 - 1.0 / D));
    if (m_.conduction && m_.eos.thermal()) diffusivity = std::max(diffusivity, m_.conduction->kappa * (std::get<materials::IdealGas>(m_.eos.model()).gamma - 1.0));
    if (diffusivity > 0.0) l.diffusion = diffusivity / (*std::min_element(rho_.begin(), rho_.end()) * h * h);
    return l;
  }
  void track_step_limits() override { track_signal_ = true; }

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
    if (solid_) {
      std::vector<double> rho;
      densities(c, y, rho);
      phases_.assign(c);
      const auto s = solid_energies(c, y, rho);
      const auto [damaged, total] = solid_fields_.damaged_mass(y, c.owned_count(), masses(c));
      std::array<double, 7> sums{s.volumetric, s.shear, s.plastic, s.failure, s.heat, damaged, total};
      if (c.halo) c.halo->sum(sums);
      return {{"volumetric_energy", sums[0]}, {"shear_energy", sums[1]}, {"plastic_work", sums[2]},
              {"failure_energy", sums[3]},    {"heat", sums[4]},         {"damaged_fraction", sums[6] > 0.0 ? sums[5] / sums[6] : 0.0}};
    }
    if (!m_.conduction || m_.mirrors.empty()) return {};
    std::vector<double> rho, heat(m_.mirrors.size(), 0.0);
    densities(c, y, rho);
    const auto mass = masses(c);
    const auto e = y.field(energy_field_);
    const double kappa = m_.conduction->kappa;
    // A corner image's heat is shared equally by its walls.
    // (Under a decomposition each interaction of a particle with an image is found on one rank:
    // a ghost's with the images of its own-particle neighbours on the rank below.)
    for_images(w_, mirrors_, c, y, [&](std::size_t i, std::size_t j, const auto& image, const Vec<D>&, double f) {
      const double Ti = m_.eos.temperature(e[i]), To = image.temperature(m_.eos.temperature(e[j]));
      const double q = mass(i) * brookshaw_heat(kappa * mass(j), Ti, To, f, rho[i], rho[j]);
      for (const std::size_t k : image.indices()) heat[k] += image.count() == 1 ? q : q / double(image.count());
    });
    if (c.halo) c.halo->sum(heat);
    std::vector<std::pair<std::string, double>> out;
    for (std::size_t k = 0; k < m_.mirrors.size(); ++k)
      if (m_.mirrors[k].temperature) out.emplace_back("wall_heat_" + std::to_string(k), heat[k]);
    if (const auto layer = heated_layer(m_); layer && layer->hot > layer->cold) {
      double area = 1.0;
      for (int d = 0; d < D; ++d)
        if (d != layer->axis) area *= c.box.length()[d];
      out.emplace_back("nusselt", heat[layer->hot_wall] / (kappa * (layer->hot - layer->cold) / layer->height * area));
    }
    return out;
  }

  /// Each particle's volume m_i / rho_i times its pressure tensor p I - S - viscous stress (the
  /// tensor it carries; images and mirrors, the walls' forces, add nothing). The pair forms of
  /// viscosity and the artificial viscosity and stress act pair by pair and have no virial here.
  void add_virial(const Context<D>& c, const State<D>& y, Virial<D>& w) const override {
    std::vector<double> rho;
    densities(c, y, rho);
    phases_.assign(c);
    std::vector<Tensor> gradv;
    if (tensor_viscosity() || solid_) velocity_gradients(w_, mirrors_, c, y, rho, gradv, scratch_, phases_.several());
    const std::span<const double> e = m_.eos.thermal() ? y.field(energy_field_) : std::span<const double>{};
    for (std::size_t i = 0; i < c.owned_count(); ++i) {
      const double p = pressure(y, i, rho[i], e.empty() ? 0.0 : e[i]) / (rho[i] * rho[i]);
      const Tensor s = stress(elastic_stress(y, i, p, rho[i]), rho[i], gradv.empty() ? Tensor::Zero() : gradv[i]);
      w.add_particle(i, c.mass_of(i) * rho[i] * s);
    }
  }
  bool has_virial() const override {
    return !m_.artificial && !m_.artificial_stress && !(m_.viscosity && !tensor_viscosity()) && !m_.boundary;
  }

  /// Density and pressure at every particle, for the frames.
  std::vector<std::pair<std::string, std::vector<double>>> particle_arrays(const Context<D>& c, const State<D>& y) const override {
    std::vector<double> rho, p(y.particles());
    densities(c, y, rho);
    phases_.assign(c);
    for (std::size_t i = 0; i < p.size(); ++i) p[i] = pressure(y, i, rho[i], m_.eos.thermal() ? y.field(energy_field_)[i] : 0.0);
    if (m_.boundary) boundary_values(c, y, rho, p);  // the walls' extrapolated pressure and density
    std::vector<std::pair<std::string, std::vector<double>>> out;
    if (!m_.continuity) out.emplace_back("density", std::move(rho));
    out.emplace_back("pressure", std::move(p));
    if (solid_) {
      std::vector<double> mises(y.particles());
      for (std::size_t i = 0; i < mises.size(); ++i) mises[i] = materials::equivalent_stress<D>(solid_fields_.deviator(y, i));
      out.emplace_back("von_mises", std::move(mises));
    }
    return out;
  }

  /// Summation density (Eq. 30a) at every particle, self term and images included (density.hpp).
  void summation_density(const Context<D>& c, const State<D>& y, std::vector<double>& rho) const {
    sph::summation_density(w_, mirrors_, c, y, rho, scratch_);
  }

 private:
  void densities(const Context<D>& c, const State<D>& y, std::vector<double>& rho) const {
    if (!m_.continuity) return summation_density(c, y, rho);
    const auto f = y.field(density_field_);
    rho.assign(f.begin(), f.end());
  }
  // g on the own particles (a ghost's body force is its owner's).
  void add_gravity(const Context<D>& c, State<D>& dydt) const {
    if (!m_.gravity.empty()) dydt.v().leftCols(Eigen::Index(c.owned_count())).colwise() += g_;
  }
  std::optional<std::size_t> thermal_field() const { return m_.eos.thermal() ? std::optional(energy_field_) : std::nullopt; }
  std::optional<std::size_t> continuity_field() const { return m_.continuity ? std::optional(density_field_) : std::nullopt; }

  // The wall particles' density and pressure (into rho and p, the fluid's on entry) and no-slip
  // velocity (wall_velocity_; wall_ marks them) from their fluid neighbours (boundary.hpp).
  void boundary_values(const Context<D>& c, const State<D>& y, std::vector<double>& rho, std::vector<double>& p) const {
    mark_walls(c, *m_.boundary, wall_);
    wall_values(w_, c, y, wall_, g_, [&](std::size_t i, double q) { return eos(i).density_at(q); }, p, rho, wall_velocity_, wall_sums_, wall_scratch_);
  }
  bool damaged(const State<D>& y, std::size_t i) const { return solid_ && solid_fields_.damaged(y, i); }
  // i's solid model (phases.hpp), or null where i is a liquid.
  const materials::ElasticPlastic* solid_of(std::size_t i) const { return phases_.solid(i); }
  // Particle i's equation of state: the term's, or its group's material's (phases.hpp; assigned
  // at the start of each evaluation).
  const materials::EquationOfState& eos(std::size_t i) const { return phases_.eos(i); }
  // The pressure; a damaged solid carries no tension.
  double pressure(const State<D>& y, std::size_t i, double rho, double e) const {
    const double p = eos(i).pressure(rho, e);
    return damaged(y, i) ? std::max(p, 0.0) : p;
  }
  // The volumetric energy per unit mass of a damaged particle, e(max(rho, rho_0)).
  double failed_energy(std::size_t i, double rho) const { return eos(i).energy(std::max(rho, eos(i).zero_pressure_density())); }
  // The elastic stress over rho^2, (p I - S) / rho^2 (compression positive), from p / rho^2.
  Tensor elastic_stress(const State<D>& y, std::size_t i, double p_over_rho2, double rho) const {
    Tensor s = p_over_rho2 * Tensor::Identity();
    if (solid_) s -= solid_fields_.deviator(y, i) / (rho * rho);
    return s;
  }
  // max_i (c_i + |v_i|) / h from the densities and squared sound speeds c2 of the equation of
  // state, with a solid's c_L^2 = (K + 2 (1 - 1/D) G) / rho, and where `locate` asks, the particle
  // where it is reached (a serial pass, which the evaluations spare themselves).
  template <class V>
  std::pair<double, long> fastest_signal(const std::vector<double>& rho, const std::vector<double>& c2, const V& v, bool locate) const {
    const auto at = [&](std::size_t i) {
      const materials::ElasticPlastic* solid = solid_of(i);
      const double c2L = solid ? c2[i] + 2.0 * (1.0 - 1.0 / D) * solid->shear_modulus / rho[i] : c2[i];
      return (std::sqrt(c2L) + v.col(Eigen::Index(i)).norm()) / w_.range();
    };
    const double best = parallel_max(rho.size(), [&](std::size_t begin, std::size_t end) { return max_over(begin, end, at); });
    if (!locate) return {best, -1};
    for (std::size_t i = 0; i < rho.size(); ++i)
      if (at(i) == best) return {best, long(i)};
    return {best, -1};
  }
  // The same for the pressure-only loop (one material, no solid) in one pass, the sound speeds
  // from the pressures at hand (EquationOfState::sound_speed2_at; detail::fastest_signal).
  template <class V>
  double fastest_signal_at_pressures(const V& v) const {
    return std::visit(
               [&](const auto& m) {
                 return parallel_max(rho_.size(), [&](std::size_t begin, std::size_t end) {
                   return detail::fastest_signal<D>(m, rho_.data(), p_.data(), v.data(), begin, end);
                 });
               },
               eos(0).model()) /
           w_.range();
  }
  bool tensor_viscosity() const { return m_.viscosity && m_.viscosity_form == ViscosityForm::tensor; }
  // Whether every particle's stress over rho^2 is p / rho^2 times the identity (s_ = p_ I): no
  // tensor viscosity, artificial stress or solid. The general loop's pairs then take scalars.
  bool isotropic_stress() const { return !tensor_viscosity() && !m_.artificial_stress && !solid_; }
  // Whether the real pairs take liquid.hpp's vector path: AVX2 and a kernel with the branch-free
  // forms, isotropic stresses (no tensor viscosity), and in the pair nothing but pressure, the
  // artificial viscosity, the pair form of viscosity, the continuity density and its diffusion,
  // XSPH and the shifting's pair sum with n = 4, with or without wall particles (no conduction,
  // energy equation, a solid's heat).
  bool liquid_rows(const Context<D>& c, std::size_t at_heat) const {
    const bool shifting_fits = !m_.shifting || (!m_.shifting->surface && !m_.shifting->correct_density && m_.shifting->exponent == 4.0);
    return vector_rows<K, D>(c) && isotropic_stress() && !m_.conduction && !m_.artificial_conductivity && !m_.eos.thermal() && shifting_fits &&
           at_heat == 0;
  }
  // The stress over rho^2: the elastic part less the viscous stress of the tensor form.
  Tensor stress(const Tensor& elastic, double rho, const Tensor& G) const {
    if (!tensor_viscosity()) return elastic;
    return with_viscous_stress<D>(*m_.viscosity, elastic, rho, G);
  }
  typename SolidFields<D>::Energies solid_energies(const Context<D>& c, const State<D>& y, const std::vector<double>& rho) const {
    return solid_fields_.energies([&](std::size_t i) { return solid_of(i); }, y, rho, c.owned_count(), masses(c),
                                  [&](std::size_t i, double r) { return solid_fields_.damaged(y, i) ? failed_energy(i, r) : eos(i).energy(r); });
  }

  K w_;
  FluidModel m_;
  Mirrors<D> mirrors_;
  SolidFields<D> solid_fields_;
  bool solid_ = false;  // whether any material is a solid: the term carries the solid's fields
  std::optional<PairViscosity<D>> pair_viscosity_;
  std::optional<ShiftWeight> shift_weight_;
  Phases phases_;    // each particle's material
  Vec<D> g_ = Vec<D>::Zero();
  double w_spacing_ = 1.0;  // w(spacing), for the artificial stress
  std::size_t density_field_ = 0, energy_field_ = 0;
  // Scratch of the last evaluation.
  mutable std::vector<double> rho_, c2_, p_;
  mutable std::pair<double, long> signal_{0.0, -1};  // the last evaluation's fastest signal
  mutable std::vector<double> cs_;                    // the sound speeds, for the liquid's vector path
  bool track_signal_ = false;                         // the pressure-only loop finds it too
  mutable std::vector<char> tensile_;
  mutable std::vector<Tensor> s_, gradv_, R_;
  mutable std::vector<double> shift_scale_, shift_sums_, shift_drift_;
  mutable std::vector<char> wall_;
  mutable std::vector<double> wall_p_, wall_sums_;
  mutable std::vector<Vec<D>> wall_velocity_;
  mutable ScatterScratch wall_scratch_;
  mutable ScatterScratch shift_scratch_;
  mutable ScatterScratch scratch_;
};

}  // namespace spam::sph
