#pragma once
// What a term asks of a spatial decomposition between its passes (core/domain.hpp implements
// it): a term whose second pass reads what its first summed over pairs (the SPAM density, the
// velocity gradient, a wall particle's extrapolated values) completes each sum on the owner and
// copies the result to the ghosts. The per-particle arrays hold `width` doubles a particle, in
// the state's order: the rank's own particles [0, owned), then its ghosts.
#include <cstddef>
#include <span>

namespace spam {

class Halo {
 public:
  virtual ~Halo() = default;
  /// Adds each ghost's entries to its owner's and clears the ghost's (a pair sum completed).
  virtual void reverse(std::span<double> values, std::size_t width) = 0;
  /// Writes each ghost's entries from its owner's.
  virtual void forward(std::span<double> values, std::size_t width) = 0;
  /// The largest of v over the ranks.
  virtual double max(double v) = 0;
  /// Every rank's values summed, in place.
  virtual void sum(std::span<double> values) = 0;
};

}  // namespace spam
