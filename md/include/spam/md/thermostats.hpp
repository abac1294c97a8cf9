#pragma once
// Thermostats and friction acting on a named group of particles. Temperatures are kT in the
// paper's reduced units (k = 1); n = D N_group is the number of thermostated degrees of freedom.
#include <cstddef>
#include <string>
#include <utility>

#include "spam/core/term.hpp"

namespace spam::md {

/// How the feedback variable responds: "scaled" divides by kT (Eq. 3b, Eq. 17c), "plain" does not
/// (the one-particle forms Eq. 16 and Eq. 6c). Both control the same temperature; they differ in
/// the thermostat's effective mass.
enum class Feedback { scaled, plain };

/// Number of particles of the scene in the selector's groups.
inline std::size_t count(const Particles& p, const GroupSelector& g) {
  std::size_t n = 0;
  for (const auto gr : p.group) n += g(gr);
  return n;
}

/// Friction -p/tau (Eq. 24): dv/dt -= v / tau. Removes heat with time scale tau.
template <int D>
class Friction final : public Term<D> {
 public:
  Friction(double tau, GroupSelector groups) : tau_(tau), groups_(std::move(groups)) {}
  std::string_view name() const override { return "friction"; }
  // -v / tau is an acceleration, whatever the particle's mass.
  TermTraits traits() const override { return {.velocity_dependent = true, .unequal_masses = true, .distributed = true}; }
  void add_rates(const Context<D>& c, const State<D>& y, State<D>& dydt) const override {
    auto a = dydt.v();
    const auto v = y.v();
    for (std::size_t i = 0; i < c.owned_count(); ++i) {  // (a ghost's rates go to its owner)
      if (groups_(c.particles.group[i])) a.col(Eigen::Index(i)) -= v.col(Eigen::Index(i)) / tau_;
    }
  }

 private:
  double tau_;
  GroupSelector groups_;
};

/// What a feedback thermostat shares: its group, target kT, relaxation time, response form, the
/// number n = D N_group of its degrees of freedom, and its variable zeta (a global of the state).
template <int D>
class FeedbackThermostat : public Term<D> {
 public:
  FeedbackThermostat(std::string var, double kT, double tau, Feedback form, GroupSelector groups, std::size_t particles)
      : var_(std::move(var)), kT_(kT), tau_(tau), form_(form), groups_(std::move(groups)), n_(double(D * particles)) {}
  void bind(const State<D>& y) override { zeta_ = y.global_index(var_); }

 protected:
  std::string var_;
  double kT_, tau_;
  Feedback form_;
  GroupSelector groups_;
  double n_;
  std::size_t zeta_ = 0;  // index of zeta in the globals
};

/// Nose-Hoover kinetic thermostat (Eq. 3; the one-particle form Eq. 16):
///   dv_i/dt = F_i/m - zeta v_i,
///   dzeta/dt = (sum m v^2 / (n kT) - 1) / tau^2       (scaled, Eq. 3b)
///   dzeta/dt = (sum m v^2 - n kT) / (n tau^2)         (plain, Eq. 16 with n = tau = 1).
/// It also integrates s' = zeta, so that E + n kT s + Q zeta^2 / 2 is conserved, with
/// Q = n kT tau^2 (scaled) or n tau^2 (plain).
template <int D>
class NoseHoover final : public FeedbackThermostat<D> {
  using Base = FeedbackThermostat<D>;
  using Base::form_, Base::groups_, Base::kT_, Base::n_, Base::tau_, Base::var_, Base::zeta_;

 public:
  using Base::Base;
  std::string_view name() const override { return "nose_hoover"; }
  TermTraits traits() const override { return {.velocity_dependent = true, .reservoir = true, .distributed = true}; }
  StateLayout variables() const override { return {{}, {var_, var_ + "_s"}}; }  // zeta, then s

  /// Under a decomposition sum m v^2 is summed over every rank's own particles, so that each
  /// rank integrates the same zeta.
  void add_rates(const Context<D>& c, const State<D>& y, State<D>& dydt) const override {
    const double zeta = y.globals()[zeta_];
    auto a = dydt.v();
    const auto v = y.v();
    double mv2 = 0.0;
    for (std::size_t i = 0; i < c.owned_count(); ++i) {  // (a ghost's rates go to its owner)
      if (!groups_(c.particles.group[i])) continue;
      a.col(Eigen::Index(i)) -= zeta * v.col(Eigen::Index(i));
      mv2 += c.mass * v.col(Eigen::Index(i)).squaredNorm();
    }
    if (c.halo) c.halo->sum(std::span<double>(&mv2, 1));
    dydt.globals()[zeta_] = form_ == Feedback::scaled ? (mv2 / (n_ * kT_) - 1.0) / (tau_ * tau_) : (mv2 - n_ * kT_) / (n_ * tau_ * tau_);
    dydt.globals()[zeta_ + 1] = zeta;
  }

  double reservoir_energy(const Context<D>&, const State<D>& y) const override {
    const double zeta = y.globals()[zeta_], s = y.globals()[zeta_ + 1];
    const double q = form_ == Feedback::scaled ? n_ * kT_ * tau_ * tau_ : n_ * tau_ * tau_;
    return n_ * kT_ * s + 0.5 * q * zeta * zeta;
  }
};

/// Configurational thermostat (Braga & Travis, J. Chem. Phys. 123, 134101 (2005); the paper's
/// Eqs. 17 and 6), feeding back on kT_conf = <F^2> / <grad^2 Phi> (Eq. 5):
///   dx_i/dt = v_i + zeta F_i,   dv_i/dt = F_i / m,
///   dzeta/dt = (sum F^2 / kT - sum grad^2 Phi) / (n tau^2)   (scaled, Eq. 17c)
///   dzeta/dt = (sum F^2 - kT sum grad^2 Phi) / (n tau^2)     (plain, Eq. 6c with n = tau = 1).
template <int D>
class ConfigurationalThermostat final : public FeedbackThermostat<D> {
  using Base = FeedbackThermostat<D>;
  using Base::form_, Base::groups_, Base::kT_, Base::n_, Base::tau_, Base::var_, Base::zeta_;

 public:
  using Base::Base;
  std::string_view name() const override { return "configurational_thermostat"; }
  TermTraits traits() const override { return {.changes_dxdt = true, .needs_forces = true}; }
  StateLayout variables() const override { return {{}, {var_}}; }

  void add_rates(const Context<D>& c, const State<D>& y, State<D>& dydt) const override {
    const double zeta = y.globals()[zeta_];
    const Columns<D>& F = *c.forces;
    auto dx = dydt.x();
    double f2 = 0.0, lap = 0.0;
    for (std::size_t i = 0; i < y.particles(); ++i) {
      if (!groups_(c.particles.group[i])) continue;
      dx.col(Eigen::Index(i)) += zeta * F.col(Eigen::Index(i));
      f2 += F.col(Eigen::Index(i)).squaredNorm();
      lap += (*c.laplacian)[i];
    }
    const double nt2 = n_ * tau_ * tau_;
    dydt.globals()[zeta_] = form_ == Feedback::scaled ? (f2 / kT_ - lap) / nt2 : (f2 - kT_ * lap) / nt2;
  }
};

}  // namespace spam::md
