#pragma once
// The state vector y of a scene: every ODE variable in one contiguous block, with typed views.
//
// Layout (N particles, D dimensions, F per-particle fields, G globals):
//   [ x : D*N | v : D*N | field_0 : N | ... | field_{F-1} : N | globals : G ]
// Positions and velocities are stored particle-major (x of particle i at D*i .. D*i+D-1), so
// that x() and v() are D x N column views. Per-particle scalar fields (density, energy, ...) and
// system variables (thermostat zeta, ...) are named; terms look them up once, at binding.
#include <algorithm>
#include <cstddef>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "spam/core/large_pages.hpp"
#include "spam/core/parallel.hpp"
#include "spam/core/vec.hpp"

namespace spam {

/// Names of the extra ODE variables a scene carries beyond positions and velocities.
struct StateLayout {
  std::vector<std::string> fields;   ///< per-particle scalars, one value per particle
  std::vector<std::string> globals;  ///< system variables, one value each
  bool operator==(const StateLayout&) const = default;
};

template <int D>
class State {
 public:
  State() = default;
  State(std::size_t particles, StateLayout layout)
      : n_(particles), layout_(std::move(layout)),
        y_(2 * D * n_ + layout_.fields.size() * n_ + layout_.globals.size(), 0.0) {}

  std::size_t particles() const { return n_; }
  const StateLayout& layout() const { return layout_; }
  bool same_shape(const State& o) const { return n_ == o.n_ && layout_ == o.layout_; }

  /// The whole vector y, as the integrators see it.
  std::span<double> data() { return y_; }
  std::span<const double> data() const { return y_; }

  ColumnsMap<D> x() { return ColumnsMap<D>(y_.data(), D, Eigen::Index(n_)); }
  ConstColumnsMap<D> x() const { return ConstColumnsMap<D>(y_.data(), D, Eigen::Index(n_)); }
  ColumnsMap<D> v() { return ColumnsMap<D>(y_.data() + D * n_, D, Eigen::Index(n_)); }
  ConstColumnsMap<D> v() const { return ConstColumnsMap<D>(y_.data() + D * n_, D, Eigen::Index(n_)); }

  /// Positions and velocities together: the first 2*D*N entries of y.
  std::span<double> phase_space() { return std::span<double>(y_).first(2 * D * n_); }
  /// Everything after positions and velocities: fields, then globals.
  std::span<double> extras() { return std::span<double>(y_).subspan(2 * D * n_); }
  std::span<const double> extras() const { return std::span<const double>(y_).subspan(2 * D * n_); }

  std::span<double> field(std::size_t k) { return std::span<double>(y_).subspan(field_offset(k), n_); }
  std::span<const double> field(std::size_t k) const {
    return std::span<const double>(y_).subspan(field_offset(k), n_);
  }
  std::span<double> globals() { return std::span<double>(y_).last(layout_.globals.size()); }
  std::span<const double> globals() const { return std::span<const double>(y_).last(layout_.globals.size()); }

  std::size_t field_index(std::string_view name) const { return index_of(layout_.fields, name, "field"); }
  std::size_t global_index(std::string_view name) const { return index_of(layout_.globals, name, "global"); }

  /// Reorders the particles: new particle k is old particle perm[k]. Globals are untouched.
  /// Written into a second buffer, which is then swapped in: the old order becomes the buffer
  /// of the next call (one per thread, kept between calls), so that a re-sort every few steps
  /// neither copies the state first nor maps fresh pages (costly: at 10^6 particles the page
  /// faults halved the speed of a run), nor leaves the heap ever larger by freeing and
  /// re-allocating blocks of tens of MB. On the threads (each entry moved alone: the same result
  /// for any count).
  void permute(std::span<const std::size_t> perm) {
    static thread_local LargeVector<double> scratch;
    LargeVector<double>& out = scratch;  // this thread's buffer, named before the threads start
    out.resize(y_.size());
    const double* const old = y_.data();
    double* const y = out.data();
    parallel_for(n_, [&](std::size_t k) {
      const std::size_t i = perm[k];
      for (int a = 0; a < D; ++a) {
        y[D * k + a] = old[D * i + a];
        y[D * n_ + D * k + a] = old[D * n_ + D * i + a];
      }
      for (std::size_t f = 0; f < layout_.fields.size(); ++f) y[field_offset(f) + k] = old[field_offset(f) + i];
    });
    const std::size_t g = layout_.globals.size();
    std::copy(y_.end() - std::ptrdiff_t(g), y_.end(), out.end() - std::ptrdiff_t(g));
    y_.swap(out);
  }

 private:
  std::size_t field_offset(std::size_t k) const { return 2 * D * n_ + k * n_; }
  static std::size_t index_of(const std::vector<std::string>& names, std::string_view name, const char* what) {
    const auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end()) throw std::out_of_range(std::string("state has no ") + what + " named " + std::string(name));
    return std::size_t(it - names.begin());
  }

  std::size_t n_ = 0;
  StateLayout layout_;
  LargeVector<double> y_;  // huge pages at 10^6 particles: 3-5% off an MD step there (benchmarks/README.md)
};

}  // namespace spam
