#pragma once
// Clumping: the thermo column close_fraction, the fraction of particles with another particle
// nearer than `distance`. Smooth particles of the rho^3 - rho^2 fluid without a core potential
// pair up and line up in strings (Sec. X); with the core (Eq. 45) no two come much closer than
// its range.
#include <array>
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
  bool distributed() const override { return true; }
  void values(System<D>& s, const State<D>& y, double, std::vector<double>& out) override {
    const NeighbourList<D>& nl = *s.neighbours_for(y);
    close_.assign(y.particles(), 0.0);
    const auto x = y.x();
    for (std::size_t i = 0; i < y.particles(); ++i) {
      for (const std::uint32_t j : nl.neighbours(i)) {
        if (s.box().minimum_image(Vec<D>(x.col(Eigen::Index(i)) - x.col(j))).squaredNorm() < d2_) close_[i] = close_[j] = 1.0;
      }
    }
    s.add_ghosts_to_owners(close_, 1);  // (a pair across a face is listed on the rank below)
    std::array<double, 2> counts{0.0, double(s.owned(y))};
    for (std::size_t i = 0; i < s.owned(y); ++i) counts[0] += close_[i] > 0.0;
    s.sum_over_ranks(counts);
    out.push_back(counts[1] > 0.0 ? counts[0] / counts[1] : 0.0);
  }

 private:
  double d2_;
  std::vector<double> close_;  // per particle: whether (above 0) it has a close neighbour
};

}  // namespace spam::md
