#pragma once
// Dynamical-systems diagnostics: a Poincare section and the largest Lyapunov exponent.
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "spam/core/diagnostic.hpp"
#include "spam/core/integrator.hpp"

namespace spam {

/// Records the first particle's phase point (x, v) and every global each time the global `var`
/// crosses zero (in either direction), linearly interpolated between steps: the Poincare section
/// zeta = 0 of a thermostated oscillator (Posch, Hoover & Vesely, Phys. Rev. A 33, 4253 (1986)).
template <int D>
class PoincareSection final : public Diagnostic<D> {
 public:
  PoincareSection(std::string var, std::string file) : var_(std::move(var)), file_(std::move(file)) {}
  std::string_view name() const override { return "poincare"; }

  void start(System<D>&, const State<D>& y, double t, double) override {
    index_ = y.global_index(var_);
    remember(y, t);
  }
  void after_step(System<D>&, const State<D>& y, double t, double) override {
    const double z = y.globals()[index_];
    if ((last_[0] < 0.0) != (z < 0.0) && z != last_[0]) {
      const double w = last_[0] / (last_[0] - z);  // fraction of the step at the crossing
      const std::vector<double> now = point(y, t);
      std::vector<double> row;
      for (std::size_t k = 1; k < now.size(); ++k) row.push_back(last_[k] + w * (now[k] - last_[k]));
      rows_.push_back(std::move(row));
    }
    remember(y, t);
  }
  std::vector<Table> tables() const override {
    std::vector<std::string> cols{"time"};
    for (const char* q : {"x", "v"})
      for (int a = 0; a < D; ++a) cols.push_back(D == 1 ? std::string(q) : fmt::format("{}{}", q, a));
    for (const auto& g : globals_) cols.push_back(g);
    return {{file_, cols, rows_}};
  }
  std::vector<std::pair<std::string, double>> results() const override { return {{"poincare_points", double(rows_.size())}}; }

  void save(ArchiveWriter& w) const override {
    w.array(last_);
    w.u64(rows_.size());
    for (const auto& row : rows_) w.array(row);
  }
  void load(ArchiveReader& r, const State<D>& y) override {
    index_ = y.global_index(var_);
    globals_ = y.layout().globals;
    const std::size_t width = 2 + 2 * D + globals_.size();
    last_ = r.array<double>("poincare last point", width);
    rows_.resize(r.count("poincare points", 8));
    for (auto& row : rows_) row = r.array<double>("poincare point", width - 1);
  }

 private:
  // [var, time, x..., v..., globals...]
  std::vector<double> point(const State<D>& y, double t) const {
    std::vector<double> p{y.globals()[index_], t};
    for (int a = 0; a < D; ++a) p.push_back(y.x()(a, 0));
    for (int a = 0; a < D; ++a) p.push_back(y.v()(a, 0));
    for (const double g : y.globals()) p.push_back(g);
    return p;
  }
  void remember(const State<D>& y, double t) {
    last_ = point(y, t);
    globals_ = y.layout().globals;
  }

  std::string var_, file_;
  std::size_t index_ = 0;
  std::vector<double> last_;
  std::vector<std::string> globals_;
  std::vector<std::vector<double>> rows_;
};

/// The largest Lyapunov exponent (Benettin et al., Meccanica 15, 9 (1980)): a companion
/// trajectory a distance delta away in the whole state space (a finite-difference tangent
/// vector), integrated by a second copy of the integrator and renormalised to delta after every
/// step; lambda = sum ln(d / delta) / elapsed time. Step operations are not applied to the
/// companion, so the loader allows this only for scenes without them.
template <int D>
class LyapunovExponent final : public Diagnostic<D> {
 public:
  LyapunovExponent(std::unique_ptr<Integrator<D>> companion, double delta, double transient)
      : integrator_(std::move(companion)), delta_(delta), transient_(transient) {}
  std::string_view name() const override { return "lyapunov"; }

  void start(System<D>& s, const State<D>& y, double t, double dt) override {
    if (!started_) {
      z_ = y;
      // Initial tangent: the same small displacement along every coordinate.
      auto zd = z_.data();
      const double e = delta_ / std::sqrt(double(zd.size()));
      for (double& c : zd) c += e;
      started_ = true;
      t0_ = t;
    }
    integrator_->start(s, z_, t, dt);
  }
  void after_step(System<D>& s, const State<D>& y, double t, double dt) override {
    integrator_->step(s, z_, t - dt, dt);
    // The companion's integrator may have told the system the displacement it measured (Verlet's
    // second kick): that of the companion, not of y, whose next neighbour check must then make
    // its own pass.
    s.forget_displacement();
    auto zd = z_.data();
    const auto yd = y.data();
    double d2 = 0.0;
    for (std::size_t k = 0; k < zd.size(); ++k) d2 += (zd[k] - yd[k]) * (zd[k] - yd[k]);
    const double d = std::sqrt(d2);
    if (t - t0_ > transient_) {
      sum_ += std::log(d / delta_);
      elapsed_ += dt;
    }
    for (std::size_t k = 0; k < zd.size(); ++k) zd[k] = yd[k] + (zd[k] - yd[k]) * (delta_ / d);
    integrator_->sync(s, z_, t, true);
  }
  void permute(std::span<const std::size_t> perm) override {
    z_.permute(perm);
    integrator_->permute(perm);
  }
  std::vector<std::string> columns() const override { return {"lyapunov_exponent"}; }
  void values(System<D>&, const State<D>&, double, std::vector<double>& out) override { out.push_back(exponent()); }
  std::vector<std::pair<std::string, double>> results() const override { return {{"lyapunov_exponent", exponent()}}; }
  double exponent() const { return elapsed_ > 0.0 ? sum_ / elapsed_ : 0.0; }

  void save(ArchiveWriter& w) const override {
    w.boolean(started_);
    for (const double v : {t0_, sum_, elapsed_}) w.f64(v);
    w.array(z_.data());
    integrator_->save(w);
  }
  void load(ArchiveReader& r, const State<D>& y) override {
    started_ = r.boolean("lyapunov started");
    t0_ = r.f64("lyapunov start time");
    sum_ = r.f64("lyapunov sum");
    elapsed_ = r.f64("lyapunov elapsed time");
    z_ = y;
    const std::vector<double> z = r.array<double>("lyapunov companion state", started_ ? y.data().size() : 0);
    std::copy(z.begin(), z.end(), z_.data().begin());
    integrator_->load(r, z_);
  }

 private:
  std::unique_ptr<Integrator<D>> integrator_;
  State<D> z_;
  double delta_, transient_;
  bool started_ = false;
  double t0_ = 0.0, sum_ = 0.0, elapsed_ = 0.0;
};

}  // namespace spam
