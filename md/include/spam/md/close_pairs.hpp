#pragma once
// Clumping: the thermo column close_fraction, the fraction of particles with another particle
// nearer than `distance`. Smooth particles of the rho^3 - rho^2 fluid without a core potential
// pair up and line up in strings (Sec. X); with the core (Eq. 45) no two come much closer than
// its range.
#include <string>
#include <vector>

#include "spam/core/diagnostic.hpp"

namespace spam::md {

template <int D>
class ClosePairs final : public Diagnostic<D> {
 public:
  explicit ClosePairs(double distance) : d2_(distance * distance) {}
  std::string_view name() const override { return "close_pairs"; }
  std::vector<std::string> columns() const override { return {"close_fraction"}; }
  void values(System<D>& s, const State<D>& y, double, std::vector<double>& out) override {
    const NeighbourList<D>& nl = *s.neighbours_for(y);
    std::vector<char> close(y.particles(), 0);
    const auto x = y.x();
    for (std::size_t i = 0; i < y.particles(); ++i) {
      for (const std::uint32_t j : nl.neighbours(i)) {
        if (s.box().minimum_image(Vec<D>(x.col(Eigen::Index(i)) - x.col(j))).squaredNorm() < d2_) close[i] = close[j] = 1;
      }
    }
    double n = 0.0;
    for (const char c : close) n += c;
    out.push_back(y.particles() ? n / double(y.particles()) : 0.0);
  }

 private:
  double d2_;
};

}  // namespace spam::md
