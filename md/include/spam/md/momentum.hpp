#pragma once
// Total momentum and internal energy, as thermo columns:
//   P = sum m v (per axis),   E_internal = E - P^2 / (2 M),   M = N m,
// the energy left after the centre-of-mass motion is taken away: vibrational energy of a chain
// bounced off a wall (Sec. III).
#include <string>
#include <vector>

#include <fmt/format.h>

#include "spam/core/diagnostic.hpp"

namespace spam::md {

template <int D>
class Momentum final : public Diagnostic<D> {
 public:
  std::string_view name() const override { return "momentum"; }
  std::vector<std::string> columns() const override {
    std::vector<std::string> c;
    for (int a = 0; a < D; ++a) c.push_back(D == 1 ? std::string("momentum") : fmt::format("momentum_{}", "xyz"[a]));
    c.push_back("internal_energy");
    return c;
  }
  void values(System<D>& s, const State<D>& y, double t, std::vector<double>& out) override {
    Vec<D> p = Vec<D>::Zero();
    double total_mass = 0.0;
    for (std::size_t i = 0; i < y.particles(); ++i) {
      p += s.mass(i) * y.v().col(Eigen::Index(i));
      total_mass += s.mass(i);
    }
    for (int a = 0; a < D; ++a) out.push_back(p[a]);
    out.push_back(s.kinetic_energy(y) + s.potential_energy(t, y) - p.squaredNorm() / (2.0 * total_mass));
  }
};

}  // namespace spam::md
