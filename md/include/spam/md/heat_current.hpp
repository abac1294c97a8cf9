#pragma once
// The heat current along a bonded chain and its Green-Kubo conductivity (for a chain, what
// LAMMPS's compute heat/flux with fix ave/correlate and an integral give):
//   J(t)      = sum_b j_b,  j_b = (v_i + v_j)/2 . f_j   chain_profile's bond current, the energy
//                                                       per unit time through bond b = (i, j);
//   C(tau)    = < J(t0) J(t0 + tau) >                    averaged over every sample as origin;
//   kappa(tau) = a / (N k T^2) int_0^tau C(s) ds          (k = 1; trapezoids),
// with N bonds of rest length a (the chain's length N a) and T the mean kinetic temperature
// <m v^2> / D over the samples. For the chain's lattice the current through the bonds is the
// whole current but for the time derivative of a bounded quantity (sum_i (x_i - i a) e_i), which
// adds nothing to the integral (Lepri, Livi & Politi, Phys. Rep. 377, 1 (2003)). kappa(tau)
// levels off once C has decayed; its value at the end of the window is the estimate, as
// chain_profile's -Q / (dT/dx) is the nonequilibrium one. Run it without thermostats (a closed
// ring, `harmonic_bonds.closed`, after a stage that sets the temperature): the equilibrium
// fluctuations of the microcanonical state are what Green and Kubo's formula integrates.
//
// The thermo column heat_current is J at the row; OUT/<file> has tau, C, kappa(tau); run.json
// has conductivity_gk (kappa at the window's end), temperature_gk and heat_current_samples.
#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "spam/core/diagnostic.hpp"
#include "spam/md/harmonic_bonds.hpp"

namespace spam::md {

template <int D>
class HeatCurrent final : public Diagnostic<D> {
 public:
  /// From time `start` on, a sample every `every` steps, correlated over lags up to `window`
  /// (a time); `bonds` is the scene's bond term.
  HeatCurrent(const HarmonicBonds<D>& bonds, double start, double window, std::uint64_t every, std::string file)
      : bonds_(bonds), start_(start), window_(window), every_(every), file_(std::move(file)) {}
  std::string_view name() const override { return "heat_current"; }
  bool even_steps() const override { return true; }
  std::vector<std::string> columns() const override { return {"heat_current"}; }

  /// J = sum over the bonds of (v_i + v_j)/2 . f_j.
  double current(const System<D>& s, const State<D>& y) const {
    double J = 0.0;
    for (const auto& b : bonds_.bonds()) J += bonds_.energy_current(s.box(), y.x(), y.v(), b);
    return J;
  }

  void values(System<D>& s, const State<D>& y, double, std::vector<double>& out) override { out.push_back(current(s, y)); }

  void after_step(System<D>& s, const State<D>& y, double t, double dt) override {
    if (t < start_ || ++step_ % every_ != 0) return;
    if (history_.empty()) {
      // The lags 0 ... L - 1 samples apart, L - 1 the last that fits the window.
      interval_ = double(every_) * dt;
      const std::size_t lags = std::size_t(window_ / interval_ + 1e-9) + 1;
      history_.assign(lags, 0.0);
      sums_.assign(lags, 0.0);
      counts_.assign(lags, 0);
    }
    const std::size_t lags = history_.size();
    const double J = current(s, y);
    history_[samples_ % lags] = J;
    ++samples_;
    for (std::size_t k = 0; k < lags && k < samples_; ++k) {
      sums_[k] += J * history_[(samples_ - 1 - k) % lags];
      ++counts_[k];
    }
    double mv2 = 0.0;
    for (Eigen::Index i = 0; i < Eigen::Index(y.particles()); ++i) mv2 += s.mass() * y.v().col(i).squaredNorm();
    temperature_sum_ += mv2 / (D * double(y.particles()));
  }

  double temperature() const { return samples_ ? temperature_sum_ / double(samples_) : 0.0; }
  /// tau, C(tau), kappa(tau) for every lag sampled.
  std::vector<std::array<double, 3>> correlation() const {
    std::vector<std::array<double, 3>> out;
    const double T = temperature(), n = double(bonds_.bonds().size());
    double integral = 0.0;
    for (std::size_t k = 0; k < sums_.size() && counts_[k] > 0; ++k) {
      const double c = sums_[k] / double(counts_[k]);
      if (k) integral += 0.5 * (c + out.back()[1]) * interval_;
      out.push_back({double(k) * interval_, c, T > 0.0 ? bonds_.length() * integral / (n * T * T) : 0.0});
    }
    return out;
  }

  std::vector<std::pair<std::string, double>> results() const override {
    const auto c = correlation();
    return {{"heat_current_samples", double(samples_)}, {"temperature_gk", temperature()}, {"conductivity_gk", c.empty() ? 0.0 : c.back()[2]}};
  }
  std::vector<Table> tables() const override {
    Table t{file_, {"tau", "correlation", "kappa"}, {}};
    for (const auto& r : correlation()) t.rows.push_back({r.begin(), r.end()});
    return {t};
  }
  void save(ArchiveWriter& w) const override {
    w.u64(step_);
    w.u64(samples_);
    w.f64(interval_);
    w.f64(temperature_sum_);
    w.array(history_);
    w.array(sums_);
    w.array(counts_);
  }
  void load(ArchiveReader& r, const State<D>&) override {
    step_ = r.u64("heat current steps");
    samples_ = r.u64("heat current samples");
    interval_ = r.f64("heat current interval");
    temperature_sum_ = r.f64("heat current temperatures");
    // Empty until the first sample, then one entry per lag.
    const std::size_t lags = samples_ ? std::size_t(window_ / interval_ + 1e-9) + 1 : 0;
    history_ = r.array<double>("heat current history", lags);
    sums_ = r.array<double>("heat current correlation", lags);
    counts_ = r.array<std::uint64_t>("heat current counts", lags);
  }

 private:
  const HarmonicBonds<D>& bonds_;
  double start_, window_;
  std::uint64_t every_, step_ = 0, samples_ = 0;
  std::string file_;
  double interval_ = 0.0, temperature_sum_ = 0.0;
  std::vector<double> history_, sums_;       // the last samples (a ring), the lag sums
  std::vector<std::uint64_t> counts_;        // origins per lag
};

}  // namespace spam::md
