#pragma once
// A Langevin thermostat as a step operation: after every step, the exact Ornstein-Uhlenbeck
// update of each velocity of the group (the "O" part of the splittings of Leimkuhler & Matthews,
// Appl. Math. Res. Express 2013, 34):
//   v <- c v + sqrt((1 - c^2) kT / m) xi,   c = exp(-dt / tau),   xi ~ N(0, 1) per component,
// friction 1 / tau (`damping` tau, a time, as LAMMPS's fix langevin `damp`) and the matching
// random force. With velocity Verlet it is the "BAB O" scheme, which samples the canonical
// distribution at kT to O(dt^2) in the configurations and exactly in the velocities of a free
// particle. The random stream (a 64-bit Mersenne twister from `seed`, Gaussians by Box-Muller)
// is drawn in the particles' order and kept in checkpoints, so that a restart is exact.
#include <cmath>
#include <numbers>
#include <random>
#include <sstream>

#include "spam/core/step_operation.hpp"

namespace spam::md {

template <int D>
class Langevin final : public StepOperation<D> {
 public:
  Langevin(double kT, double damping, std::uint64_t seed, GroupSelector groups)
      : kT_(kT), tau_(damping), rng_(seed), groups_(std::move(groups)) {}
  std::string_view name() const override { return "langevin"; }

  void start(double, double dt) override { c_ = std::exp(-dt / tau_); }

  bool apply(System<D>& s, State<D>& y, double) override {
    auto v = y.v();
    const auto& g = s.particles().group;
    const double spread = std::sqrt(1.0 - c_ * c_);
    for (std::size_t i = 0; i < y.particles(); ++i) {
      if (!groups_(g[i])) continue;
      const double sigma = spread * std::sqrt(kT_ / s.mass(i));
      for (int a = 0; a < D; ++a) v(a, Eigen::Index(i)) = c_ * v(a, Eigen::Index(i)) + sigma * gaussian();
    }
    return true;
  }

  void save(ArchiveWriter& w) const override {
    w.section("langevin");
    std::ostringstream state;
    state << rng_;
    w.str(state.str());
  }
  void load(ArchiveReader& r) override {
    r.section("langevin");
    std::istringstream state(r.str("langevin random stream"));
    state >> rng_;
    if (!state) r.fail("the Langevin thermostat's random stream does not read back");
  }

 private:
  // One standard normal number from two uniform ones in (0, 1] (Box-Muller, the cosine branch):
  // no state beyond the generator's.
  double gaussian() {
    const double u1 = (double(rng_() >> 11) + 1.0) * 0x1.0p-53, u2 = double(rng_() >> 11) * 0x1.0p-53;
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }

  double kT_, tau_, c_ = 1.0;
  std::mt19937_64 rng_;
  GroupSelector groups_;
};

}  // namespace spam::md
