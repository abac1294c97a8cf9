#pragma once
// A Langevin thermostat as a step operation: after every step, the exact Ornstein-Uhlenbeck
// update of each velocity of the group (the "O" part of the splittings of Leimkuhler & Matthews,
// Appl. Math. Res. Express 2013, 34):
//   v <- c v + sqrt((1 - c^2) kT / m) xi,   c = exp(-dt / tau),   xi ~ N(0, 1) per component,
// friction 1 / tau (`damping` tau, a time, as LAMMPS's fix langevin `damp`) and the matching
// random force. With velocity Verlet it is the "BAB O" scheme, which samples the canonical
// distribution at kT to O(dt^2) in the configurations and exactly in the velocities of a free
// particle. The random numbers are counter-based (the idea of Salmon et al.'s Random123, SC11):
// each component's Gaussian is a hash of the seed, the step and the particle's id (SplitMix64's
// mixer, two rounds a number, Box-Muller), not a draw from a stream. So a particle gets the same
// kicks whatever the particles' order or the rank that holds it, and a run on any number of
// ranks is the one-process run; the checkpoint keeps the step count.
#include <cmath>
#include <cstdint>
#include <numbers>

#include "spam/core/step_operation.hpp"

namespace spam::md {

template <int D>
class Langevin final : public StepOperation<D> {
 public:
  Langevin(double kT, double damping, std::uint64_t seed, GroupSelector groups)
      : kT_(kT), tau_(damping), seed_(mix(seed)), groups_(std::move(groups)) {}
  std::string_view name() const override { return "langevin"; }
  bool even_steps() const override { return true; }
  // (Distributed: each rank kicks its own particles, by their ids.)
  bool distributed() const override { return true; }

  void start(double, double dt) override { c_ = std::exp(-dt / tau_); }

  bool apply(System<D>& s, State<D>& y, double) override {
    auto v = y.v();
    const auto& g = s.particles().group;
    const auto& id = s.particles().id;
    const double spread = std::sqrt(1.0 - c_ * c_);
    const std::uint64_t step = mix(seed_ ^ mix(++steps_));
    for (std::size_t i = 0; i < s.owned(y); ++i) {
      if (!groups_(g[i])) continue;
      const double sigma = spread * std::sqrt(kT_ / s.mass(i));
      for (int a = 0; a < D; ++a) v(a, Eigen::Index(i)) = c_ * v(a, Eigen::Index(i)) + sigma * gaussian(step, id[i], a);
    }
    return true;
  }

  void save(ArchiveWriter& w) const override {
    w.section("langevin");
    w.u64(steps_);
  }
  void load(ArchiveReader& r) override {
    r.section("langevin");
    steps_ = r.u64("langevin steps");
  }

 private:
  // SplitMix64's output function (Steele, Lea & Flood, OOPSLA 2014): a bijection of 64 bits
  // whose outputs for successive inputs pass BigCrush.
  static std::uint64_t mix(std::uint64_t z) {
    z += 0x9e3779b97f4a7c15;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9;
    z = (z ^ (z >> 27)) * 0x94d049bb133111eb;
    return z ^ (z >> 31);
  }
  // A standard normal number for particle `id`'s component a at the step's key, from two
  // uniform ones in (0, 1] (Box-Muller, the cosine branch).
  static double gaussian(std::uint64_t step, std::int64_t id, int a) {
    const std::uint64_t h1 = mix(step ^ mix(std::uint64_t(id) * std::uint64_t(D) + std::uint64_t(a))), h2 = mix(h1);
    const double u1 = (double(h1 >> 11) + 1.0) * 0x1.0p-53, u2 = double(h2 >> 11) * 0x1.0p-53;
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }

  double kT_, tau_, c_ = 1.0;
  std::uint64_t seed_, steps_ = 0;  // the seed, mixed; the steps taken
  GroupSelector groups_;
};

}  // namespace spam::md
