#pragma once
// The simulation box: an axis-aligned cell [lo, hi), periodic or open per axis.
#include <array>
#include <cmath>

#include "spam/core/vec.hpp"

namespace spam {

template <int D>
struct Box {
  Vec<D> lo = Vec<D>::Zero();
  Vec<D> hi = Vec<D>::Ones();
  std::array<bool, D> periodic{};

  Vec<D> length() const { return hi - lo; }

  /// The shortest periodic image of a separation vector (unchanged on open axes). Separations
  /// in the pair loops are rarely more than one period off, so a compare-and-shift loop is both
  /// exact and cheaper than a division and a rounding call.
  [[gnu::always_inline]] Vec<D> minimum_image(Vec<D> d) const {
    for (int a = 0; a < D; ++a) {
      if (periodic[a]) {
        const double L = hi[a] - lo[a], half = 0.5 * L;
        // Far off (a corrupted input, a particle shot across many periods): one division first,
        // so that the loops below never run long.
        if (std::abs(d[a]) > 4.0 * L) [[unlikely]] d[a] = far(d[a], L);
        while (d[a] > half) d[a] -= L;
        while (d[a] < -half) d[a] += L;
      }
    }
    return d;
  }

  // fmod is exact, so |d| < L after it; kept out of line, off the pair loops' path.
  [[gnu::cold, gnu::noinline]] static double far(double d, double L) { return std::fmod(d, L); }

  /// Maps a position into [lo, hi) on periodic axes.
  Vec<D> wrap(Vec<D> x) const {
    for (int a = 0; a < D; ++a) {
      if (periodic[a] && !(x[a] >= lo[a] && x[a] < hi[a])) {  // inside: unchanged, and no division
        const double L = hi[a] - lo[a];
        x[a] -= L * std::floor((x[a] - lo[a]) / L);
        if (x[a] >= hi[a]) x[a] = lo[a];  // guards the round-off case x = hi
      }
    }
    return x;
  }
};

}  // namespace spam
