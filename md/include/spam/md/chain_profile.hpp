#pragma once
// Long-time averaged profiles along a bonded chain, for heat flow (Sec. IV, Fig. 5):
//   T_kinetic(i)         = <m v_i^2> / D                          (Eq. 4, per particle),
//   T_configurational(i) = <F_i^2> / <grad_i^2 Phi>               (Eq. 5, per particle),
//   J(i -> i+1)          = <(v_i + v_{i+1})/2 . f_{i+1}>           energy current through bond i,
// with f_{i+1} the force of the bond on particle i+1 (Lepri, Livi & Politi, Phys. Rep. 377, 1
// (2003)). In a steady state every bond carries the same mean current Q. The conductivity
// kappa = -Q / (dT/dx) takes the kinetic temperature gradient from a straight-line fit over the
// middle half of the chain, away from the thermostated ends and their boundary jumps.
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "spam/core/diagnostic.hpp"
#include "spam/md/harmonic_bonds.hpp"

namespace spam::md {

template <int D>
class ChainProfile final : public Diagnostic<D> {
 public:
  /// Averages from time `start` on, every `every` steps; `bonds` is the scene's bond term.
  ChainProfile(const HarmonicBonds<D>& bonds, double start, std::uint64_t every, std::string file)
      : bonds_(bonds), start_(start), every_(every), file_(std::move(file)) {}
  std::string_view name() const override { return "chain_profile"; }
  bool even_steps() const override { return true; }

  void after_step(System<D>& s, const State<D>& y, double t, double) override {
    if (t < start_ || ++step_ % every_ != 0) return;
    const std::size_t n = y.particles();
    if (mv2_.empty()) {
      mv2_.assign(n, 0.0);
      f2_.assign(n, 0.0);
      lap_.assign(n, 0.0);
      current_.assign(bonds_.bonds().size(), 0.0);
    }
    s.configurational(t, y, forces_, laplacian_);
    const auto& id = s.particles().id;
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t i = std::size_t(id[k]);
      mv2_[i] += s.mass() * y.v().col(Eigen::Index(k)).squaredNorm();
      f2_[i] += forces_.col(Eigen::Index(k)).squaredNorm();
      lap_[i] += laplacian_[k];
    }
    for (std::size_t b = 0; b < bonds_.bonds().size(); ++b) current_[b] += bonds_.energy_current(s.box(), y.x(), y.v(), bonds_.bonds()[b]);
    ++samples_;
  }

  std::vector<double> kinetic_profile() const {
    std::vector<double> t(mv2_.size());
    for (std::size_t i = 0; i < t.size(); ++i) t[i] = mv2_[i] / (D * double(samples_));
    return t;
  }
  std::vector<double> configurational_profile() const {
    std::vector<double> t(f2_.size());
    for (std::size_t i = 0; i < t.size(); ++i) t[i] = lap_[i] != 0.0 ? f2_[i] / lap_[i] : 0.0;
    return t;
  }
  /// Mean energy current over all bonds (positive: towards higher ids).
  double heat_flux() const {
    double q = 0.0;
    for (const double c : current_) q += c;
    return samples_ ? q / (double(samples_) * double(current_.size())) : 0.0;
  }
  /// Slope of T_kinetic against particle index over the middle half of the chain.
  double temperature_gradient() const {
    const std::vector<double> t = kinetic_profile();
    const std::size_t lo = t.size() / 4, hi = t.size() - t.size() / 4;
    double sx = 0, sy = 0, sxx = 0, sxy = 0, n = 0;
    for (std::size_t i = lo; i < hi; ++i) {
      const double xi = double(i);
      sx += xi, sy += t[i], sxx += xi * xi, sxy += xi * t[i], n += 1;
    }
    return n > 1 ? (n * sxy - sx * sy) / (n * sxx - sx * sx) : 0.0;
  }

  std::vector<std::pair<std::string, double>> results() const override {
    const double g = temperature_gradient(), q = heat_flux();
    return {{"profile_samples", double(samples_)}, {"heat_flux", q}, {"temperature_gradient", g},
            {"conductivity", g != 0.0 ? -q / g : 0.0}};
  }
  void save(ArchiveWriter& w) const override {
    w.u64(step_);
    w.u64(samples_);
    for (const auto* v : {&mv2_, &f2_, &lap_, &current_}) w.array(*v);
  }
  void load(ArchiveReader& r, const State<D>& y) override {
    step_ = r.u64("chain profile steps");
    samples_ = r.u64("chain profile samples");
    // Empty until the first sample, then one value per particle (per bond for the current).
    const std::size_t n = samples_ ? y.particles() : 0;
    for (auto* v : {&mv2_, &f2_, &lap_}) *v = r.array<double>("chain profile sums", n);
    current_ = r.array<double>("chain profile bond currents", samples_ ? bonds_.bonds().size() : 0);
  }
  std::vector<Table> tables() const override {
    Table t{file_, {"index", "T_kinetic", "T_configurational"}, {}};
    const std::vector<double> tk = kinetic_profile(), tc = configurational_profile();
    for (std::size_t i = 0; i < tk.size(); ++i) t.rows.push_back({double(i + 1), tk[i], tc[i]});
    return {t};
  }

 private:
  const HarmonicBonds<D>& bonds_;
  double start_;
  std::uint64_t every_, step_ = 0, samples_ = 0;
  std::string file_;
  std::vector<double> mv2_, f2_, lap_, current_;
  Columns<D> forces_;
  std::vector<double> laplacian_;
};

}  // namespace spam::md
