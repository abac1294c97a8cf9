#pragma once
// Mixing of the free-expansion streams (Sec. VIII, Fig. 10). The gas starts in one square of a
// periodic cell and streams into the empty squares, where it meets the gas of the neighbouring
// periodic images of the same square. A particle is "mixed" once it is nearer to another image
// of its source square than to its own: its unwrapped position u (initial position plus the
// accumulated minimum-image displacements of every step) satisfies round((u - c) / L) != 0 on
// some axis, c the square's centre and L the period. Without interpenetration the streams stop
// at the midlines between the images and nothing mixes; the thermo column mixing_fraction is
// the fraction of particles past them.
#include <cmath>
#include <string>
#include <vector>

#include "spam/core/diagnostic.hpp"

namespace spam::md {

template <int D>
class StreamMixing final : public Diagnostic<D> {
 public:
  explicit StreamMixing(Vec<D> centre) : centre_(centre) {}
  std::string_view name() const override { return "mixing"; }
  std::vector<std::string> columns() const override { return {"mixing_fraction"}; }

  void start(System<D>& s, const State<D>& y, double, double) override {
    if (!u_.empty()) return;  // a later stage: keep accumulating
    const std::size_t n = y.particles();
    u_.assign(D * n, 0.0);
    prev_.assign(D * n, 0.0);
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t i = std::size_t(s.particles().id[k]);
      for (int a = 0; a < D; ++a) u_[D * i + a] = prev_[D * i + a] = y.x()(a, Eigen::Index(k));
    }
  }
  void after_step(System<D>& s, const State<D>& y, double, double) override {
    for (std::size_t k = 0; k < y.particles(); ++k) {
      const std::size_t i = std::size_t(s.particles().id[k]);
      Vec<D> d;
      for (int a = 0; a < D; ++a) d[a] = y.x()(a, Eigen::Index(k)) - prev_[D * i + a];
      d = s.box().minimum_image(d);
      for (int a = 0; a < D; ++a) {
        u_[D * i + a] += d[a];
        prev_[D * i + a] = y.x()(a, Eigen::Index(k));
      }
    }
  }
  void values(System<D>& s, const State<D>& y, double, std::vector<double>& out) override { out.push_back(fraction(s, y)); }
  std::vector<std::pair<std::string, double>> results() const override { return {{"mixing_fraction", last_}}; }

  void save(ArchiveWriter& w) const override {
    w.array(u_);
    w.array(prev_);
    w.f64(last_);
  }
  void load(ArchiveReader& r, const State<D>& y) override {
    u_ = r.array<double>("unwrapped positions");
    const std::size_t n = u_.empty() ? 0 : D * y.particles();
    if (u_.size() != n) r.fail("unwrapped positions: wrong count");
    prev_ = r.array<double>("previous positions", n);
    last_ = r.f64("mixing fraction");
  }

 private:
  double fraction(System<D>& s, const State<D>& y) {
    if (u_.empty()) return 0.0;
    std::size_t mixed = 0;
    const Vec<D> L = s.box().length();
    for (std::size_t i = 0; i < y.particles(); ++i) {
      for (int a = 0; a < D; ++a) {
        if (s.box().periodic[a] && std::round((u_[D * i + a] - centre_[a]) / L[a]) != 0.0) {
          ++mixed;
          break;
        }
      }
    }
    return last_ = double(mixed) / double(y.particles());
  }

  Vec<D> centre_;
  std::vector<double> u_, prev_;  // by particle id: unwrapped and last wrapped positions
  double last_ = 0.0;
};

}  // namespace spam::md
