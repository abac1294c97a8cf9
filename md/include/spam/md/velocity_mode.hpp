#pragma once
// One Fourier mode of the velocity field, for standing waves: the amplitude
//   a(t) = (2 / N) sum_i v_i,c sin(k . x_i)
// of component c along the wavevector k (k . L a multiple of 2 pi on periodic axes), as a thermo
// column, and its angular frequency from the zero crossings of a(t) (found after every step,
// located by linear interpolation): n crossings at t_1 < ... < t_n give omega = pi (n - 1) /
// (t_n - t_1), written to run.json as mode_angular_frequency (with mode_crossings).
#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "spam/core/diagnostic.hpp"

namespace spam::md {

template <int D>
class VelocityMode final : public Diagnostic<D> {
 public:
  VelocityMode(Vec<D> k, int component) : k_(k), c_(component) {}
  std::string_view name() const override { return "velocity_mode"; }
  std::vector<std::string> columns() const override { return {"mode_amplitude"}; }
  bool distributed() const override { return true; }

  void start(System<D>& s, const State<D>& y, double t, double) override {
    if (!started_) last_ = {t, amplitude(s, y)}, started_ = true;
  }
  void after_step(System<D>& s, const State<D>& y, double t, double) override {
    const double a = amplitude(s, y);
    if ((a > 0.0) != (last_.second > 0.0) && a != last_.second) {
      latest_ = last_.first + (t - last_.first) * last_.second / (last_.second - a);
      if (crossings_++ == 0) first_ = latest_;
    }
    last_ = {t, a};
  }
  void values(System<D>& s, const State<D>& y, double, std::vector<double>& out) override { out.push_back(amplitude(s, y)); }
  std::vector<std::pair<std::string, double>> results() const override {
    const double omega = crossings_ > 1 ? std::numbers::pi * double(crossings_ - 1) / (latest_ - first_) : 0.0;
    return {{"mode_angular_frequency", omega}, {"mode_crossings", double(crossings_)}};
  }
  void save(ArchiveWriter& w) const override {
    w.boolean(started_);
    for (const double v : {last_.first, last_.second, first_, latest_}) w.f64(v);
    w.u64(crossings_);
  }
  void load(ArchiveReader& r, const State<D>&) override {
    started_ = r.boolean("mode started");
    last_.first = r.f64("mode time");
    last_.second = r.f64("mode amplitude");
    first_ = r.f64("first crossing");
    latest_ = r.f64("last crossing");
    crossings_ = r.u64("crossings");
  }

 private:
  // Summed over the own particles, then over the ranks.
  double amplitude(System<D>& s, const State<D>& y) const {
    std::array<double, 2> sum{0.0, double(s.owned(y))};  // the sum, the particles
    const auto x = y.x(), v = y.v();
    for (Eigen::Index i = 0; i < Eigen::Index(s.owned(y)); ++i) sum[0] += v(c_, i) * std::sin(k_.dot(x.col(i)));
    s.sum_over_ranks(sum);
    return 2.0 * sum[0] / std::max(sum[1], 1.0);
  }

  Vec<D> k_;
  int c_;
  bool started_ = false;
  std::pair<double, double> last_{0.0, 0.0};
  double first_ = 0.0, latest_ = 0.0;
  std::uint64_t crossings_ = 0;
};

}  // namespace spam::md
