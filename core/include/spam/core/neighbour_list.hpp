#pragma once
// Cell list + Verlet skin neighbour search, shared by MD and SPAM.
//
// build() bins particles into cells no smaller than r_list = cutoff + skin and stores, for every
// particle i, the particles j > i within r_list (a half list, each pair once, in compressed
// sparse-row form). The list stays valid until some particle has moved more than skin/2 since the
// build: then no pair can have come from beyond r_list to within the cutoff. Periodic axes use
// the minimum image, so a periodic length must be at least 2 r_list. The build is threaded and
// gives the same list for any thread count.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "spam/core/box.hpp"
#include "spam/core/parallel.hpp"
#include "spam/core/vec.hpp"

namespace spam {

template <int D>
class NeighbourList {
 public:
  NeighbourList(double cutoff, double skin) : cutoff_(cutoff), skin_(skin) {
    if (!(cutoff > 0.0) || !(skin >= 0.0)) throw std::invalid_argument("neighbour list needs cutoff > 0 and skin >= 0");
  }

  double cutoff() const { return cutoff_; }
  double skin() const { return skin_; }
  double list_radius() const { return cutoff_ + skin_; }
  std::size_t builds() const { return builds_; }
  std::size_t pairs() const { return index_.size(); }

  /// Throws std::invalid_argument if a periodic axis is shorter than 2 (cutoff + skin).
  void check_box(const Box<D>& box) const {
    for (int a = 0; a < D; ++a) {
      if (box.periodic[a] && box.length()[a] < 2.0 * list_radius()) {
        throw std::invalid_argument("periodic box length " + std::to_string(box.length()[a]) + " on axis " +
                                    std::to_string(a) + " is shorter than 2 (cutoff + skin) = " +
                                    std::to_string(2.0 * list_radius()));
      }
    }
  }

  void build(const Box<D>& box, ConstColumnsMap<D> x) {
    check_box(box);
    const std::size_t n = std::size_t(x.cols());
    const Grid grid = make_grid(box, x);
    // Counting sort of particles into cells.
    std::vector<std::uint32_t> cell(n);
    std::vector<std::uint32_t> cell_start(grid.cells + 1, 0);
    for (std::size_t i = 0; i < n; ++i) {
      cell[i] = grid.cell_of(box.wrap(x.col(Eigen::Index(i))));
      ++cell_start[cell[i] + 1];
    }
    std::partial_sum(cell_start.begin(), cell_start.end(), cell_start.begin());
    std::vector<std::uint32_t> members(n);
    {
      std::vector<std::uint32_t> fill(cell_start.begin(), cell_start.end() - 1);
      for (std::size_t i = 0; i < n; ++i) members[fill[cell[i]]++] = std::uint32_t(i);
    }
    // Each thread lists the neighbours of its chunk of particles; the chunks are then joined in
    // order, so the list is the same whatever the thread count.
    const double r2 = list_radius() * list_radius();
    const int threads = thread_count(n);
    std::vector<std::vector<std::uint32_t>> parts(static_cast<std::size_t>(threads));
    start_.assign(n + 1, 0);
#pragma omp parallel num_threads(threads)
    {
      const int t = omp_get_thread_num();
      const auto [begin, end] = chunk(n, t, threads);
      std::vector<std::uint32_t>& mine = parts[std::size_t(t)];
      std::vector<std::uint32_t> around;
      std::uint32_t stencil_of = std::numeric_limits<std::uint32_t>::max();
      for (std::size_t i = begin; i < end; ++i) {
        const Vec<D> xi = x.col(Eigen::Index(i));
        const std::size_t first = mine.size();
        // Particles are kept in cell order, so consecutive ones mostly share their stencil.
        if (cell[i] != stencil_of) grid.neighbour_cells(stencil_of = cell[i], around);
        for (const std::uint32_t c : around) {
          // A cell's members are in increasing order: skip those up to i at once.
          const std::uint32_t* m = members.data() + cell_start[c];
          const std::uint32_t* const last = members.data() + cell_start[c + 1];
          if (m == last || last[-1] <= i) continue;
          m = std::upper_bound(m, last, std::uint32_t(i));
          for (; m != last; ++m) {
            const std::uint32_t j = *m;
            if (box.minimum_image(x.col(j) - xi).squaredNorm() < r2) mine.push_back(j);
          }
        }
        // In cell order (after a re-sort) the stencil's cells already give increasing j.
        if (!std::is_sorted(mine.begin() + std::ptrdiff_t(first), mine.end())) std::sort(mine.begin() + std::ptrdiff_t(first), mine.end());
        start_[i + 1] = mine.size() - first;
      }
    }
    std::partial_sum(start_.begin(), start_.end(), start_.begin());
    index_.resize(start_[n]);
    for (int t = 0; t < threads; ++t) {
      const std::size_t begin = chunk(n, t, threads).first;
      std::copy(parts[std::size_t(t)].begin(), parts[std::size_t(t)].end(), index_.begin() + std::ptrdiff_t(start_[begin]));
    }
    x_at_build_ = x;
    ++builds_;
  }

  /// The largest distance a particle has moved since the build (infinite if never built for
  /// this many particles).
  double max_displacement(const Box<D>& box, ConstColumnsMap<D> x) const {
    if (x_at_build_.cols() != x.cols() || builds_ == 0) return std::numeric_limits<double>::infinity();
    double d2 = 0.0;
    for (Eigen::Index i = 0; i < x.cols(); ++i) d2 = std::max(d2, box.minimum_image(x.col(i) - x_at_build_.col(i)).squaredNorm());
    return std::sqrt(d2);
  }

  /// True if the list was never built for these particles, or if a particle has moved more
  /// than half the skin since the build.
  bool needs_rebuild(const Box<D>& box, ConstColumnsMap<D> x) const { return max_displacement(box, x) > 0.5 * skin_; }

  /// The permutation that puts particles in cell order (stable): new index k is old perm[k].
  std::vector<std::size_t> cell_order(const Box<D>& box, ConstColumnsMap<D> x) const {
    const Grid grid = make_grid(box, x);
    std::vector<std::uint32_t> cell(std::size_t(x.cols()));
    for (Eigen::Index i = 0; i < x.cols(); ++i) cell[std::size_t(i)] = grid.cell_of(box.wrap(x.col(i)));
    std::vector<std::size_t> perm(cell.size());
    std::iota(perm.begin(), perm.end(), std::size_t{0});
    std::stable_sort(perm.begin(), perm.end(), [&](std::size_t a, std::size_t b) { return cell[a] < cell[b]; });
    return perm;
  }

  /// Checkpoints: the positions of the last build (the list is a function of them and the box)
  /// and the build count.
  const Columns<D>& reference_positions() const { return x_at_build_; }
  void restore(const Box<D>& box, const Columns<D>& x_at_build, std::size_t builds) {
    if (x_at_build.cols() > 0) build(box, ConstColumnsMap<D>(x_at_build.data(), D, x_at_build.cols()));
    builds_ = builds;
  }

  /// Neighbours j > i of particle i, ascending, within cutoff + skin at the last build.
  std::span<const std::uint32_t> neighbours(std::size_t i) const {
    return std::span<const std::uint32_t>(index_).subspan(start_[i], start_[i + 1] - start_[i]);
  }

 private:
  // Cells of side >= r_list covering the box (periodic axes) or the particles' extent (open axes).
  struct Grid {
    std::array<std::uint32_t, D> n{};
    std::array<bool, D> periodic{};
    Vec<D> origin, inverse_size;
    std::uint32_t cells = 1;

    std::uint32_t cell_of(const Vec<D>& x) const {
      std::uint32_t c = 0;
      for (int a = D - 1; a >= 0; --a) {
        const double s = std::floor((x[a] - origin[a]) * inverse_size[a]);
        const auto k = std::uint32_t(std::clamp(s, 0.0, double(n[a] - 1)));
        c = c * n[a] + k;
      }
      return c;
    }

    // The distinct cells within one cell of `c` (itself included), wrapping on periodic axes.
    void neighbour_cells(std::uint32_t c, std::vector<std::uint32_t>& out) const {
      std::array<std::uint32_t, D> k{};
      for (int a = 0; a < D; ++a) {
        k[a] = c % n[a];
        c /= n[a];
      }
      out.clear();
      std::array<int, D> off{};
      off.fill(-1);
      while (true) {
        bool inside = true;
        std::uint32_t id = 0;
        for (int a = D - 1; a >= 0; --a) {
          long q = long(k[a]) + off[a];
          if (periodic[a]) {
            q = (q + long(n[a])) % long(n[a]);
          } else if (q < 0 || q >= long(n[a])) {
            inside = false;
            break;
          }
          id = id * n[a] + std::uint32_t(q);
        }
        if (inside) out.push_back(id);
        int a = 0;
        while (a < D && off[a] == 1) off[a++] = -1;
        if (a == D) break;
        ++off[a];
      }
      std::sort(out.begin(), out.end());
      out.erase(std::unique(out.begin(), out.end()), out.end());
    }
  };

  Grid make_grid(const Box<D>& box, ConstColumnsMap<D> x) const {
    Grid g;
    const double r = list_radius();
    // Open axes: cover the particles' extent; cap the count so that empty space costs little.
    const double max_cells_per_axis = std::max(1.0, std::pow(4.0 * double(x.cols()) + 1.0, 1.0 / D));
    for (int a = 0; a < D; ++a) {
      g.periodic[a] = box.periodic[a];
      double lo = box.lo[a], extent = box.length()[a];
      if (!box.periodic[a]) {
        lo = x.cols() ? x.row(a).minCoeff() : 0.0;
        extent = x.cols() ? x.row(a).maxCoeff() - lo : 0.0;
      }
      const double cells = std::clamp(std::floor(extent / r), 1.0, box.periodic[a] ? 1e6 : max_cells_per_axis);
      g.n[a] = std::uint32_t(cells);
      g.origin[a] = lo;
      g.inverse_size[a] = extent > 0.0 ? cells / extent : 0.0;
      g.cells *= g.n[a];
    }
    return g;
  }

  double cutoff_, skin_;
  std::vector<std::size_t> start_{0};
  std::vector<std::uint32_t> index_;
  Columns<D> x_at_build_;
  std::size_t builds_ = 0;
};

}  // namespace spam
