#pragma once
// Total momentum and internal energy, as thermo columns:
//   P = sum m v (per axis),   E_internal = E - P^2 / (2 M),   M = N m,
// the energy left after the centre-of-mass motion is taken away: vibrational energy of a chain
// bounced off a wall (Sec. III).
#include <array>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "spam/core/diagnostic.hpp"

namespace spam::md {

template <int D>
class Momentum final : public Diagnostic<D> {
 public:
  std::string_view name() const override { return "momentum"; }
  bool distributed() const override { return true; }
  std::vector<std::string> columns() const override {
    std::vector<std::string> c;
    for (int a = 0; a < D; ++a) c.push_back(D == 1 ? std::string("momentum") : fmt::format("momentum_{}", "xyz"[a]));
    c.push_back("internal_energy");
    return c;
  }
  void values(System<D>& s, const State<D>& y, double t, std::vector<double>& out) override {
    std::array<double, D + 1> sums{};  // momentum, mass: over the own particles, then the ranks
    for (std::size_t i = 0; i < s.owned(y); ++i) {
      for (int a = 0; a < D; ++a) sums[std::size_t(a)] += s.mass(i) * y.v()(a, Eigen::Index(i));
      sums[D] += s.mass(i);
    }
    s.sum_over_ranks(sums);
    const Vec<D> p = Eigen::Map<const Vec<D>>(sums.data());
    const double total_mass = sums[D];
    for (int a = 0; a < D; ++a) out.push_back(p[a]);
    out.push_back(s.kinetic_energy(y) + s.potential_energy(t, y) - p.squaredNorm() / (2.0 * total_mass));
  }
};

}  // namespace spam::md
