#pragma once
// The SPAM continuum equations (the paper's Sec. VIII) as one term over the shared neighbour
// list, templated on the kernel K so that the pair loops inline it. Per particle i, with
// grad_i w_ij the kernel gradient at x_i - x_j and v_ij = v_i - v_j:
//
//   density     rho_i = sum_j m w_ij, self term included (summation, Eq. 30a), or
//               drho_i/dt = sum_j m v_ij . grad_i w_ij (continuity, Eq. 31b);
//   gradients   (grad v)_i = sum_j m (v_j - v_i) grad_i w_ij / rho_i, and the same for T (only
//               with viscosity or conduction);
//   stress      P_i = p(rho_i, e_i) I - eta (grad v + grad v^T - (2/D) div v I) - zeta div v I,
//               Q_i = -kappa grad T_i;
//   motion      dv_i/dt = -sum_j m [(P/rho^2)_i + (P/rho^2)_j + Pi_ij I] . grad_i w_ij  (Eq. 32b),
//               Pi_ij Monaghan's artificial viscosity (if set);
//   energy      de_i/dt = 1/2 sum_j m v_ij . [(P/rho^2)_i + (P/rho^2)_j + Pi_ij I] . grad_i w_ij
//                         - sum_j m [(Q/rho^2)_i + (Q/rho^2)_j] . grad_i w_ij,
//               the work and heat of Eq. 2c in the conservative form (summed over particles it
//               balances the kinetic energy change pair by pair);
//   XSPH        dx_i/dt = v_i + eps sum_j m (v_j - v_i) w_ij / rho_ij (Monaghan; Eq. 34 with
//               eps = 1), rho_ij the arithmetic or geometric mean density.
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

#include "spam/core/term.hpp"
#include "spam/materials/eos.hpp"
#include "spam/materials/transport.hpp"
#include "spam/sph/pairs.hpp"

namespace spam::sph {

/// Monaghan's XSPH velocity (Eq. 34).
struct Xsph {
  double epsilon = 1.0;
  bool geometric = false;  ///< geometric rather than arithmetic mean density
};

/// What the fluid is made of and which equations it uses: the case lists only what the scene needs.
struct FluidModel {
  materials::EquationOfState eos{materials::Polytrope{}};
  bool continuity = false;  ///< density from Eq. 31b (a state field) instead of the sum Eq. 30a
  std::optional<materials::Viscosity> viscosity;
  std::optional<materials::Conduction> conduction;
  std::optional<materials::ArtificialViscosity> artificial;
  std::optional<Xsph> xsph;
};

template <int D, class K>
class Fluid final : public Term<D> {
 public:
  using Tensor = Eigen::Matrix<double, D, D>;

  Fluid(K kernel, FluidModel model) : w_(kernel), m_(std::move(model)) {}

  std::string_view name() const override { return "spam"; }
  double cutoff() const override { return w_.range(); }
  const K& kernel() const { return w_; }
  const FluidModel& model() const { return m_; }

  TermTraits traits() const override {
    const bool dissipative = m_.viscosity || m_.conduction || m_.artificial;
    TermTraits t;
    t.velocity_dependent = dissipative || m_.continuity || m_.eos.thermal() || m_.xsph;
    t.changes_dxdt = bool(m_.xsph);
    t.conservative = !t.velocity_dependent;
    return t;
  }

  StateLayout variables() const override {
    StateLayout l;
    if (m_.continuity) l.fields.push_back("density");
    if (m_.eos.thermal()) l.fields.push_back("energy");
    return l;
  }
  void bind(const State<D>& y) override {
    if (m_.continuity) density_field_ = y.field_index("density");
    if (m_.eos.thermal()) energy_field_ = y.field_index("energy");
  }
  /// A continuity density starts from the summation density of the initial positions.
  void prepare(const Context<D>& c, State<D>& y) const override {
    if (!m_.continuity) return;
    std::vector<double> rho;
    summation_density(c, y, rho);
    std::copy(rho.begin(), rho.end(), y.field(density_field_).begin());
  }

  void add_rates(const Context<D>& c, const State<D>& y, State<D>& dydt) const override {
    const std::size_t n = y.particles();
    const double m = c.mass;
    densities(c, y, rho_);
    const auto v = y.v();
    const std::span<const double> e = m_.eos.thermal() ? y.field(energy_field_) : std::span<const double>{};

    // Per-particle stress over rho^2 and heat flux over rho^2.
    s_.resize(n);
    q_.assign(n, Vec<D>::Zero());
    c2_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double ei = e.empty() ? 0.0 : e[i];
      s_[i] = Tensor::Identity() * (m_.eos.pressure(rho_[i], ei) / (rho_[i] * rho_[i]));
      c2_[i] = m_.eos.sound_speed2(rho_[i], ei);
    }
    if (m_.viscosity || m_.conduction) {
      gradv_.assign(n, Tensor::Zero());
      gradT_.assign(n, Vec<D>::Zero());
      for_pairs(c, y, [&](std::size_t i, std::size_t j, const Vec<D>& r, double f) {
        const Vec<D> g = -f * r;  // grad_i w_ij; grad_j w_ji = -g
        const Vec<D> dv = v.col(Eigen::Index(j)) - v.col(Eigen::Index(i));
        gradv_[i] += m * g * dv.transpose();
        gradv_[j] += m * g * dv.transpose();  // (v_i - v_j) grad_j w_ji
        if (m_.conduction) {
          const double dT = m_.eos.temperature(e[j]) - m_.eos.temperature(e[i]);
          gradT_[i] += m * dT * g;
          gradT_[j] += m * dT * g;
        }
      });
      for (std::size_t i = 0; i < n; ++i) {
        const double inv_rho2 = 1.0 / (rho_[i] * rho_[i]);
        if (m_.viscosity) {
          const Tensor G = gradv_[i] / rho_[i];
          const double div = G.trace();
          const Tensor shear = G + G.transpose() - (2.0 / D) * div * Tensor::Identity();
          s_[i] -= (m_.viscosity->shear * shear + m_.viscosity->bulk * div * Tensor::Identity()) * inv_rho2;
        }
        if (m_.conduction) q_[i] = -m_.conduction->kappa * gradT_[i] / rho_[i] * inv_rho2;
      }
    }

    auto a = dydt.v();
    auto dx = dydt.x();
    std::span<double> de = m_.eos.thermal() ? dydt.field(energy_field_) : std::span<double>{};
    std::span<double> drho = m_.continuity ? dydt.field(density_field_) : std::span<double>{};
    const double h = w_.range();
    for_pairs(c, y, [&](std::size_t i, std::size_t j, const Vec<D>& r, double f) {
      const Vec<D> g = -f * r;  // grad_i w_ij
      const Vec<D> vij = v.col(Eigen::Index(i)) - v.col(Eigen::Index(j));
      Tensor A = s_[i] + s_[j];
      if (m_.artificial) A.diagonal().array() += artificial(i, j, r, vij, h);
      const Vec<D> Ag = A * g;
      a.col(Eigen::Index(i)) -= m * Ag;
      a.col(Eigen::Index(j)) += m * Ag;
      if (!de.empty()) {
        const double work = 0.5 * m * vij.dot(Ag);
        const double heat = -m * (q_[i] + q_[j]).dot(g);
        de[i] += work + heat;
        de[j] += work - heat;
      }
      if (!drho.empty()) {
        const double d = m * vij.dot(g);
        drho[i] += d;
        drho[j] += d;
      }
      if (m_.xsph) {
        const double rij = m_.xsph->geometric ? std::sqrt(rho_[i] * rho_[j]) : 0.5 * (rho_[i] + rho_[j]);
        const Vec<D> u = (m_.xsph->epsilon * m * w_.value(r.norm()) / rij) * vij;
        dx.col(Eigen::Index(i)) -= u;
        dx.col(Eigen::Index(j)) += u;
      }
    });
  }

  /// Barotropic: sum_i m e(rho_i) (Eq. 43); with the energy equation: the internal energy sum_i m e_i.
  double potential_energy(const Context<D>& c, const State<D>& y) const override {
    double u = 0.0;
    if (m_.eos.thermal()) {
      for (const double e : y.field(energy_field_)) u += c.mass * e;
      return u;
    }
    std::vector<double> rho;
    densities(c, y, rho);
    for (const double r : rho) u += c.mass * m_.eos.energy(r);
    return u;
  }

  /// The fastest signal over the kernel range, max_i (c_i + |v_i|) / h: the CFL estimate.
  std::pair<double, long> signal_rate(const Context<D>& c, const State<D>& y) const override {
    std::vector<double> rho;
    densities(c, y, rho);
    double best = 0.0;
    long who = -1;
    for (std::size_t i = 0; i < y.particles(); ++i) {
      const double e = m_.eos.thermal() ? y.field(energy_field_)[i] : 0.0;
      const double s = (std::sqrt(m_.eos.sound_speed2(rho[i], e)) + y.v().col(Eigen::Index(i)).norm()) / w_.range();
      if (s > best) best = s, who = long(i);
    }
    return {best, who};
  }

  /// Density and pressure at every particle, for the frames.
  std::vector<std::pair<std::string, std::vector<double>>> particle_arrays(const Context<D>& c, const State<D>& y) const override {
    std::vector<double> rho, p(y.particles());
    densities(c, y, rho);
    for (std::size_t i = 0; i < p.size(); ++i) p[i] = m_.eos.pressure(rho[i], m_.eos.thermal() ? y.field(energy_field_)[i] : 0.0);
    std::vector<std::pair<std::string, std::vector<double>>> out;
    if (!m_.continuity) out.emplace_back("density", std::move(rho));
    out.emplace_back("pressure", std::move(p));
    return out;
  }

  /// Summation density (Eq. 30a) at every particle, self term included.
  void summation_density(const Context<D>& c, const State<D>& y, std::vector<double>& rho) const {
    rho.assign(y.particles(), c.mass * w_.value(0.0));
    for_pairs_within(c, y, w_.range(), [&](std::size_t i, std::size_t j, const Vec<D>&, double r2) {
      const double wij = c.mass * w_.value(std::sqrt(r2));
      rho[i] += wij;
      rho[j] += wij;
    });
  }

 private:
  void densities(const Context<D>& c, const State<D>& y, std::vector<double>& rho) const {
    if (!m_.continuity) return summation_density(c, y, rho);
    const auto f = y.field(density_field_);
    rho.assign(f.begin(), f.end());
  }

  // Monaghan's Pi_ij for an approaching pair (v_ij . r_ij < 0), else 0.
  double artificial(std::size_t i, std::size_t j, const Vec<D>& r, const Vec<D>& vij, double h) const {
    const double vr = vij.dot(r);
    if (vr >= 0.0) return 0.0;
    const auto& av = *m_.artificial;
    const double mu = h * vr / (r.squaredNorm() + av.epsilon * h * h);
    const double cij = 0.5 * (std::sqrt(c2_[i]) + std::sqrt(c2_[j])), rhoij = 0.5 * (rho_[i] + rho_[j]);
    return (-av.alpha * cij * mu + av.beta * mu * mu) / rhoij;
  }

  // f(i, j, r = x_i - x_j, -(dw/dr)/r) for every listed pair closer than h.
  template <class F>
  void for_pairs(const Context<D>& c, const State<D>& y, F&& f) const {
    for_pairs_within(c, y, w_.range(), [&](std::size_t i, std::size_t j, const Vec<D>& r, double r2) {
      f(i, j, r, w_.minus_derivative_over_r(std::sqrt(r2)));
    });
  }

  K w_;
  FluidModel m_;
  std::size_t density_field_ = 0, energy_field_ = 0;
  // Scratch of the last evaluation.
  mutable std::vector<double> rho_, c2_;
  mutable std::vector<Tensor> s_, gradv_;
  mutable std::vector<Vec<D>> q_, gradT_;
};

}  // namespace spam::sph
