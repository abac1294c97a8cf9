#pragma once
// Cell list + Verlet skin neighbour search, shared by MD and SPAM.
//
// build() bins particles into cells no smaller than r_list = cutoff + skin and stores, for every
// particle i, the particles j > i within r_list (a half list, each pair once, in compressed
// sparse-row form). The list stays valid while no pair it left out (beyond r_list at the
// build) has closed its gap to the cutoff: staleness() bounds that from each pair's distance at
// the build and the difference of the two displacements since. Periodic axes use
// the minimum image, so a periodic length must be at least 2 r_list. The build is threaded and
// gives the same list for any thread count.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numeric>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "spam/core/box.hpp"
#include "spam/core/large_pages.hpp"
#include "spam/core/parallel.hpp"
#include "spam/core/simd.hpp"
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
    split_.reset();
    // Counting sort of particles into cells (the buffers are kept from build to build).
    cell_.resize(n);
    cell_start_.assign(grid.cells + 1, 0);
    bool inside = true;   // every position inside the box on the periodic axes
    bool ordered = true;  // the particles in cell order: a run of cells holds increasing indices
    for (std::size_t i = 0; i < n; ++i) {
      const Vec<D> xi = x.col(Eigen::Index(i));
      inside = inside && in_box(box, xi);
      cell_[i] = grid.cell_of(box, xi);
      ordered = ordered && (i == 0 || cell_[i - 1] <= cell_[i]);
      ++cell_start_[cell_[i] + 1];
    }
    std::partial_sum(cell_start_.begin(), cell_start_.end(), cell_start_.begin());
    // In cell order, inside the box, the members are the identity (a stable sort of sorted
    // cells): list_in_order() needs no members_.
    const bool direct = inside && ordered;
    if (!direct) {
      members_.resize(n);
      fill_.assign(cell_start_.begin(), cell_start_.end() - 1);
      for (std::size_t i = 0; i < n; ++i) members_[fill_[cell_[i]]++] = std::uint32_t(i);
    }
    list(box, grid, x, inside, direct);
  }

  /// cell_order() and build() in one: the particles' cells are found once, for the sort and the
  /// list. reorder(perm) must put every per-particle array, positions included, in the order
  /// perm (new k = old perm[k]) and return the positions so reordered, on which the list is
  /// built. Returns perm, valid until the next call.
  template <class Reorder>
  std::span<const std::size_t> sort_and_build(const Box<D>& box, ConstColumnsMap<D> x, Reorder&& reorder) {
    check_box(box);
    const std::size_t n = std::size_t(x.cols());
    const Grid grid = make_grid(box, x);
    split_.reset();
    const bool inside = sort_into_cells(box, x, grid);
    if (!inside) {  // the general path's members: in cell order, the identity
      members_.resize(n);
      std::iota(members_.begin(), members_.end(), std::uint32_t{0});
    }
    const ConstColumnsMap<D> sorted = reorder(std::span<const std::size_t>(perm_));
    if (std::size_t(sorted.cols()) != n) throw std::logic_error("NeighbourList::sort_and_build: reorder changed the particle count");
    list(box, grid, sorted, inside, inside);
    return perm_;
  }

 private:
  struct Grid;

  // On the periodic axes, inside the box.
  static bool in_box(const Box<D>& box, const Vec<D>& x) {
    bool in = true;
    for (int a = 0; a < D; ++a) in = in && (!box.periodic[a] || (x[a] >= box.lo[a] && x[a] < box.hi[a]));
    return in;
  }

  // The counting sort (stable) of the particles by cell: perm_ (new k = old perm_[k]), the cells
  // in the new order in cell_, their starts in cell_start_; fill_ and members_ are scratch.
  // True if every position is inside the box on the periodic axes.
  bool sort_into_cells(const Box<D>& box, ConstColumnsMap<D> x, const Grid& grid) {
    const std::size_t n = std::size_t(x.cols());
    fill_.resize(n);  // each particle's cell, in the old order
    cell_start_.assign(grid.cells + 1, 0);
    bool inside = true;
    for (std::size_t i = 0; i < n; ++i) {
      const Vec<D> xi = x.col(Eigen::Index(i));
      inside = inside && in_box(box, xi);
      ++cell_start_[(fill_[i] = grid.cell_of(box, xi)) + 1];
    }
    std::partial_sum(cell_start_.begin(), cell_start_.end(), cell_start_.begin());
    perm_.resize(n);
    cell_.resize(n);
    members_.assign(cell_start_.begin(), cell_start_.end() - 1);  // where each cell's next member goes
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t k = members_[fill_[i]]++;
      perm_[k] = i;
      cell_[k] = fill_[i];
    }
    return inside;
  }

  // The list from the binning in cell_, cell_start_ (and members_ unless `direct`: the particles
  // in cell order and inside the box).
  void list(const Box<D>& box, const Grid& grid, ConstColumnsMap<D> x, bool inside, bool direct) {
    const std::size_t n = std::size_t(x.cols());
    box_ = box;
    inside_ = inside;
    for (std::size_t code = 0; code < offset_.size(); ++code) {
      for (int a = 0; a < D; ++a) {
        const std::size_t k = (code >> (2 * a)) & 3u;
        offset_[code][a] = k == 1 ? box.length()[a] : k == 2 ? -box.length()[a] : 0.0;
      }
    }
    // Each thread lists the neighbours of its chunk of particles; the chunks are then joined in
    // order, so the list is the same whatever the thread count.
    const double r2 = list_radius() * list_radius();
    const int threads = thread_count(n);
    parts_.resize(std::size_t(threads));
    share_threads(grid, n, threads, direct);
    start_.resize(n + 1);  // every entry is written below: rows end where their part has got to
    start_[0] = 0;
    wraps_.resize(n);
    int far = 0;
    const bool vector = simd::avx2();
    // A region even for a team of one (unlike the per-step loops, parallel.hpp): the runtime's
    // system call, once a build, costs nothing here, and the loop ran 7% slower as a lambda
    // called without the region.
#pragma omp parallel num_threads(threads) reduction(| : far)
    {
      const int t = omp_get_thread_num();
      const std::size_t begin = bounds_[std::size_t(t)], end = bounds_[std::size_t(t) + 1];
      Part& mine = parts_[std::size_t(t)];
      mine.used = 0;
      if (direct) {
        if (vector) {
          list_in_order_avx2(grid, x.data(), begin, end, mine, r2);
        } else {
          list_in_order<false>(grid, x.data(), begin, end, mine, r2);
        }
      }
      // The general path, cell by cell through members_ (no rows left to it in cell order).
      std::vector<Adjacent> around;
      std::uint32_t stencil_of = std::numeric_limits<std::uint32_t>::max();
      for (std::size_t i = direct ? end : begin; i < end; ++i) {
        const Vec<D> xi = x.col(Eigen::Index(i));
        const std::size_t first = mine.used;
        // Consecutive particles mostly share their cell, and so their stencil.
        if (cell_[i] != stencil_of) grid.stencil(stencil_of = cell_[i], around, false);
        for (std::size_t k = 0; k < around.size(); ++k) {
          const Adjacent& c = around[k];
          // A cell's members (and a run's, in cell order) are in increasing order: skip those up
          // to i at once.
          const std::uint32_t* m = members_.data() + cell_start_[c.cell];
          const std::uint32_t* const last = members_.data() + cell_start_[c.cell + c.cells];
          if (m == last || last[-1] <= i) continue;
          if (*m <= i) m = std::upper_bound(m, last, std::uint32_t(i));
          mine.reserve(std::size_t(last - m));
          std::uint32_t* const out = mine.j.data() + mine.used;
          std::uint8_t* const image = mine.image.data() + mine.used;
          std::size_t hits = 0;
          if (inside) {
            // The stencil cell's periodic image is the pair's: no minimum image per candidate.
            // Every candidate is written and kept if near (no branch: most are not).
            const Vec<D> xs = xi + offset_[c.image];
            for (; m != last; ++m) {
              out[hits] = *m;
              image[hits] = c.image;
              hits += (xs - x.col(*m)).squaredNorm() < r2;
            }
          } else {
            // Positions outside the box (a rebuild within a step): the minimum image of each
            // candidate, once per distinct cell.
            if (k > 0 && around[k - 1].cell == c.cell) continue;
            for (; m != last; ++m) {
              const Vec<D> d = xi - x.col(*m);
              const Vec<D> r = box.minimum_image(d);
              if (r.squaredNorm() >= r2) continue;
              out[hits] = *m;
              image[hits++] = image_code(d, r, far);
            }
          }
          mine.used += hits;
        }
        if (!std::is_sorted(mine.j.begin() + std::ptrdiff_t(first), mine.j.begin() + std::ptrdiff_t(mine.used))) sort_row(mine, first);
        start_[i + 1] = mine.used;
        wraps_[i] = std::any_of(mine.image.begin() + std::ptrdiff_t(first), mine.image.begin() + std::ptrdiff_t(mine.used), [](std::uint8_t code) { return code != 0; });
      }
      // start_[i + 1] holds the entries of i's part up to and including row i: the part's
      // offset in the whole list (the entries of the parts before it) is added to its rows.
      if (threads > 1) {  // the parts joined in order, each thread copying its own
#pragma omp barrier
        std::size_t offset = 0;
        for (int s = 0; s < t; ++s) offset += parts_[std::size_t(s)].used;
        if (offset > 0) {
          for (std::size_t i = begin; i < end; ++i) start_[i + 1] += offset;
        }
#pragma omp single
        {
          std::size_t total = 0;
          for (const Part& p : parts_) total += p.used;
          index_.resize(total);
          image_.resize(total);
        }  // (the single's barrier: the list has its size)
        std::copy_n(mine.j.begin(), mine.used, index_.begin() + std::ptrdiff_t(offset));
        std::copy_n(mine.image.begin(), mine.used, image_.begin() + std::ptrdiff_t(offset));
      }
    }
    if (threads == 1) {  // the one part is the list: swapped in, the old list kept as scratch
      parts_[0].j.resize(start_[n]);
      parts_[0].image.resize(start_[n]);
      index_.swap(parts_[0].j);
      image_.swap(parts_[0].image);
    }
    exact_images_ = far == 0;
    x_at_build_.assign(x.data(), x.data() + std::ptrdiff_t(D) * x.cols());
    grid_ = grid;
    direct_ = direct;
    ++builds_;
  }

 public:
  /// Row i of the list as arrays, for hand-written pair loops: its neighbours j and their image
  /// codes, whose offsets (image_offsets) x_i - x_j + offset makes the separation, while
  /// exact_images() holds (else the minimum image of x_i - x_j is the separation).
  /// `wraps` is false where every image code of the row is 0 (no pair across a periodic face),
  /// so that a loop may leave the offsets out.
  struct Row {
    const std::uint32_t* j;
    const std::uint8_t* image;
    std::size_t size;
    bool wraps;
  };
  Row row(std::size_t i) const { return {index_.data() + start_[i], image_.data() + start_[i], start_[i + 1] - start_[i], wraps_[i] != 0}; }
  const Vec<D>* image_offsets() const { return offset_.data(); }
  /// Where each row starts in the list (n + 1 entries, the last the pair count): the pairs
  /// before particle i, for balancing threads by pairs (parallel.hpp's balanced_chunk).
  std::span<const std::size_t> row_starts() const { return start_; }
  bool exact_images() const { return exact_images_; }

  /// f(j, r) for every listed neighbour j of particle i, with r = x_i - x_j their minimum-image
  /// separation at positions x (D x N, as at the build). The periodic image of each pair is
  /// fixed at the build: it holds while the particles move continuously, which needs_rebuild()
  /// sees to (a particle wrapped into the box since the build asks for a rebuild).
  template <class F>
  [[gnu::always_inline]] void for_each_neighbour(std::size_t i, const double* x, F&& f) const {
    Vec<D> xi;
    for (int a = 0; a < D; ++a) xi[a] = x[D * i + a];
    const std::uint32_t* j = index_.data() + start_[i];
    const std::uint32_t* const last = index_.data() + start_[i + 1];
    const std::uint8_t* code = image_.data() + start_[i];
    if (exact_images_) [[likely]] {
      for (; j != last; ++j, ++code) {
        Vec<D> r;
        for (int a = 0; a < D; ++a) r[a] = (xi[a] - x[D * *j + a]) + offset_[*code][a];
        f(*j, r);
      }
    } else {
      for (; j != last; ++j) {
        Vec<D> r;
        for (int a = 0; a < D; ++a) r[a] = xi[a] - x[D * *j + a];
        f(*j, box_.minimum_image(r));
      }
    }
  }

  /// The largest distance a particle has moved since the build (infinite if never built for
  /// this many particles; a particle wrapped across a periodic face since counts a period).
  double max_displacement(ConstColumnsMap<D> x) const {
    if (built_count() != std::size_t(x.cols()) || builds_ == 0) return std::numeric_limits<double>::infinity();
    // One branch-free pass over the plain differences. A particle wrapped into the box since the
    // build (the fixed pair images of for_each_neighbour do not follow it) has moved by a period,
    // at least 2 (cutoff + skin) (check_box), so it too asks for a rebuild.
    // On the threads: a maximum is exact, so the same for any count.
    const double* p = x.data();
    const double* q = x_at_build_.data();
    const auto squared = [&](std::size_t i) { return squared_distance(p, q, i); };
    return std::sqrt(parallel_max(std::size_t(x.cols()), [&](std::size_t begin, std::size_t end) {
      return simd::fastest([&] {
        if constexpr (D == 2) {
          return max_over_fours(begin, end, [&](std::size_t i, simd::Double4 (&d)[2]) {
            for (std::size_t h = 0; h < 2; ++h) {
              simd::Double4 a, b;
              std::memcpy(&a, p + 2 * i + 4 * h, sizeof a);
              std::memcpy(&b, q + 2 * i + 4 * h, sizeof b);
              d[h] = a - b;
            }
          }, squared);
        } else {
          return max_over(begin, end, squared);
        }
      });
    }));
  }

  /// How stale the list is at positions x: staleness() of their displacements since the build,
  /// or max_displacement() where that is at most skin/2 (a bound as well, and no second pass).
  double staleness(ConstColumnsMap<D> x) const {
    const double largest = max_displacement(x);
    if (!(largest > 0.5 * skin_) || !std::isfinite(largest)) return largest;
    const double* p = x.data();
    const double* q = x_at_build_.data();
    return staleness<1>({largest}, {0.5 * skin_}, [=](std::size_t i) {
      return std::array<Vec<D>, 1>{Vec<D>(Eigen::Map<const Vec<D>>(p + D * i) - Eigen::Map<const Vec<D>>(q + D * i))};
    })[0];
  }

  /// True if the list was never built for these particles, or if a pair it left out may have
  /// come within the cutoff since the build (staleness() above half the skin); a particle
  /// wrapped across a periodic face counts as moved a period.
  bool needs_rebuild(ConstColumnsMap<D> x) const { return staleness(x) > 0.5 * skin_; }

  /// The pair criterion for K sets of displacements d_i since the build (displaced(i) returns
  /// particle i's K displacement vectors; largest[k] is at least every |d_i| of set k): for each
  /// set an upper bound on g_ij = (r_list - r_ij + |d_i - d_j|) / 2 over the pairs of distinct
  /// particles i, j that the list left out, r_ij their distance at the build (at least
  /// r_list = cutoff + skin, or for the other images of a listed pair at least a period less its
  /// distance). While it is at most skin/2 the list holds every pair within the cutoff: a pair
  /// left out is now at least r_ij - |d_i - d_j| = r_list - 2 g_ij >= cutoff apart. The
  /// criterion "|d_i| <= skin/2 for every i" (LAMMPS's, max_displacement()) bounds g_ij by
  /// (|d_i| + |d_j|) / 2 with every particle paired with the fastest; here a particle is paired
  /// only with the particles that were near it at the build, each by its own distance and the
  /// difference of the two displacements, so that one fast particle among slow neighbours (the
  /// fastest of 10^6 moves 1.4 times as far as the fastest of 10^3) passes half the skin
  /// without a rebuild, until it has nearly closed the gap to a particle it did not list.
  ///
  /// At the build a pair in cells more than two apart on some axis (on the grid's cells, the
  /// periodic axes wrapped) was at least two cell sides, 2 w, apart: it counts with
  /// largest - (w - cutoff/2 - skin/2) (at least its g_ij). Of the pairs nearer, those with both
  /// |d_i| and |d_j| at most floor[k] count as floor[k] (at least their g_ij); each particle above
  /// it (rare: the fast tail) is paired with every member of the 5^D cells around its own. The
  /// bound is the largest of these, never above largest[k]. A set whose largest is at most its
  /// floor keeps largest, as does every set when the particles above the floor would take more
  /// work than two passes over all. The bound grows by at most the distance any particle moves
  /// next (each d_i does), so that a floor below skin/2 by that distance gives a bound that still
  /// decides after the move.
  template <std::size_t K, class Displaced>
  std::array<double, K> staleness(const std::array<double, K>& largest, const std::array<double, K>& floor, Displaced&& displaced) const {
    std::vector<std::uint32_t> fast;  // the particles above a floor
    if (usable(largest, floor)) {
      for (std::size_t i = 0, n = built_count(); i < n; ++i) {
        const std::array<Vec<D>, K> d = displaced(i);
        bool above = false;
        for (std::size_t k = 0; k < K; ++k) above = above || (largest[k] > floor[k] && d[k].squaredNorm() > floor[k] * floor[k]);
        if (above) [[unlikely]] fast.push_back(std::uint32_t(i));
      }
    }
    return staleness<K>(largest, floor, fast, displaced);
  }
  /// The same, where the caller has found the particles above the floors (`fast`: every i with
  /// some |d_i[k]| > floor[k], and any others), as Verlet does in its second kick.
  template <std::size_t K, class Displaced>
  std::array<double, K> staleness(const std::array<double, K>& largest, const std::array<double, K>& floor, std::span<const std::uint32_t> fast,
                                  Displaced&& displaced) const {
    std::array<double, K> bound = largest;
    const std::size_t n = built_count();
    if (!usable(largest, floor)) return bound;
    std::size_t around = 1;  // the cells around one, and then the members expected in them
    for (int a = 0; a < D; ++a) around *= std::min<std::size_t>(grid_.n[a], 5);
    around = around * n / std::max<std::size_t>(grid_.cells, 1) + 1;
    if (fast.size() * around > 2 * n) return bound;  // more work than two passes: the plain bound
    const double r_list = list_radius();
    const double listed2 = r_list * r_list * (1.0 - 1e-12);  // nearer at the build: in the list, whatever its round-off
    double period = std::numeric_limits<double>::infinity();  // the shortest period
    for (int a = 0; a < D; ++a) {
      if (box_.periodic[a]) period = std::min(period, box_.length()[a]);
    }
    const auto built = [&](std::size_t i) { return Vec<D>(Eigen::Map<const Vec<D>>(x_at_build_.data() + D * i)); };
    // The cells' shifts give the minimum image where every build position was inside the box
    // and every periodic axis has six cells or more (then an image two cells off is nearer than
    // half a period); otherwise each pair takes its minimum image.
    bool shifted = inside_;
    for (int a = 0; a < D; ++a) shifted = shifted && (!grid_.periodic[a] || grid_.n[a] >= 6);
    std::array<double, K> pairs;
    for (std::size_t k = 0; k < K; ++k) pairs[k] = std::max(floor[k], largest[k] - far_slack());
    for (const std::uint32_t i : fast) {
      const std::array<Vec<D>, K> di = displaced(i);
      const Vec<D> bi = built(i);
      // A pair whose gap is at least `reach` has g_ij <= (r_list - gap + |d_i| + largest) / 2,
      // no more than the bound so far: it is passed over on its distance alone.
      double reach = 0.0;
      for (std::size_t k = 0; k < K; ++k) reach = std::max(reach, r_list + di[k].norm() + largest[k] - 2.0 * pairs[k]);
      for_each_cell_near(cell_[i], [&](std::uint32_t c, const Vec<D>& shift) {
        for (std::uint32_t m = cell_start_[c]; m < cell_start_[c + 1]; ++m) {
          const std::uint32_t j = direct_ ? m : members_[m];
          if (j == i) continue;
          const Vec<D> r = bi - (built(j) + shift);
          const double r2 = (shifted ? r : box_.minimum_image(r)).squaredNorm();
          if (r2 >= listed2 && r2 >= reach * reach) continue;
          // The nearest image the list left out: this one if it was beyond r_list, else another.
          const double gap = r2 >= listed2 ? std::sqrt(r2) : period - std::sqrt(r2);
          if (!(gap < reach)) continue;  // and open axes: no other image
          const std::array<Vec<D>, K> dj = displaced(j);
          for (std::size_t k = 0; k < K; ++k) pairs[k] = std::max(pairs[k], 0.5 * (r_list - gap + (di[k] - dj[k]).norm()));
        }
      });
    }
    for (std::size_t k = 0; k < K; ++k) {
      if (largest[k] > floor[k]) bound[k] = std::min(bound[k], pairs[k]);
    }
    return bound;
  }

  /// The permutation that puts particles in cell order (stable): new index k is old perm[k].
  std::vector<std::size_t> cell_order(const Box<D>& box, ConstColumnsMap<D> x) const {
    // On a list of its own: this one's cells belong to its build (staleness reads them).
    NeighbourList scratch(cutoff_, skin_);
    scratch.sort_into_cells(box, x, scratch.make_grid(box, x));
    return std::vector<std::size_t>(scratch.perm_.begin(), scratch.perm_.end());
  }

  /// Checkpoints: the positions of the last build (the list is a function of them and the box)
  /// and the build count.
  ConstColumnsMap<D> reference_positions() const { return ConstColumnsMap<D>(x_at_build_.data(), D, Eigen::Index(built_count())); }
  void restore(const Box<D>& box, const Columns<D>& x_at_build, std::size_t builds) {
    if (x_at_build.cols() > 0) build(box, ConstColumnsMap<D>(x_at_build.data(), D, x_at_build.cols()));
    builds_ = builds;
  }

  /// For the next build only: on open axis `axis`, a face between cells at coordinate `at`, so
  /// that no cell holds particles from both sides (a decomposed domain's own particles below,
  /// its ghosts above: on the highest axis, the most significant in cell order, the ghosts then
  /// follow every own particle in cell order).
  void split_at(int axis, double at) { split_ = Split{axis, at}; }

  /// Empties the rows of particles `first` and above (a decomposed domain's ghosts, whose pairs
  /// among themselves the ranks that own them list); their pairs with lower rows stay.
  void keep_rows(std::size_t first) {
    const std::size_t n = start_.size() - 1;
    if (first >= n) return;
    const std::size_t end = start_[first];
    std::fill(start_.begin() + std::ptrdiff_t(first) + 1, start_.end(), end);
    std::fill(wraps_.begin() + std::ptrdiff_t(first), wraps_.end(), std::uint8_t{0});
    index_.resize(end);
    image_.resize(end);
  }

  /// Neighbours j > i of particle i, ascending, within cutoff + skin at the last build.
  std::span<const std::uint32_t> neighbours(std::size_t i) const {
    return std::span<const std::uint32_t>(index_).subspan(start_[i], start_[i + 1] - start_[i]);
  }

 private:
  std::size_t built_count() const { return x_at_build_.size() / std::size_t(D); }

  // |p_i - q_i|^2 for positions p and q (D per particle).
  [[gnu::always_inline]] static double squared_distance(const double* p, const double* q, std::size_t i) {
    double s = 0.0;
    for (int a = 0; a < D; ++a) {
      const double d = p[D * i + a] - q[D * i + a];
      s += d * d;
    }
    return s;
  }

  // Whether staleness() has work: a set above its floor, and cells of the current particles.
  template <std::size_t K>
  bool usable(const std::array<double, K>& largest, const std::array<double, K>& floor) const {
    bool any = false;
    for (std::size_t k = 0; k < K; ++k) any = any || largest[k] > floor[k];
    return any && builds_ > 0 && cell_.size() == built_count();
  }

  // f(c, shift) for every cell c within two cells of `cell` on each axis (wrapped on the
  // periodic axes, cut at the faces of open ones), each once; shift is what a member's position
  // adds to be seen from `cell` across a wrapped face (+-L on such an axis, else 0): the
  // minimum image on axes of six cells or more, when every position is inside the box.
  template <class F>
  void for_each_cell_near(std::uint32_t cell, F&& f) const {
    std::array<std::array<std::uint32_t, 5>, D> near;
    std::array<std::array<double, 5>, D> shift;
    std::array<std::uint32_t, D> count{}, stride{};
    std::uint32_t s = 1;
    for (int a = 0; a < D; ++a) {
      const std::uint32_t n = grid_.n[a], k = cell / s % n;
      stride[a] = s;
      s *= n;
      if (grid_.periodic[a] && n <= 5) {
        for (std::uint32_t q = 0; q < n; ++q) {
          shift[a][count[a]] = 0.0;
          near[a][count[a]++] = q;
        }
      } else {
        const double L = box_.length()[a];
        for (int o = -2; o <= 2; ++o) {
          long q = long(k) + o;
          double by = 0.0;
          if (grid_.periodic[a] && q < 0) by = -L;
          if (grid_.periodic[a] && q >= long(n)) by = L;
          if (grid_.periodic[a]) q = (q + long(n)) % long(n);
          if (q < 0 || q >= long(n)) continue;
          shift[a][count[a]] = by;
          near[a][count[a]++] = std::uint32_t(q);
        }
      }
    }
    std::array<std::uint32_t, D> at{};
    while (true) {
      std::uint32_t c = 0;
      Vec<D> by;
      for (int a = 0; a < D; ++a) {
        c += near[a][at[a]] * stride[a];
        by[a] = shift[a][at[a]];
      }
      f(c, by);
      int a = 0;
      while (a < D && ++at[a] == count[a]) at[a++] = 0;
      if (a == D) return;
    }
  }

  // w - cutoff/2 - skin/2 for the narrowest side w of the cells that can lie three apart (on a
  // periodic axis of at least 6 cells, an open one of at least 4), or infinity if none can.
  double far_slack() const {
    double w = std::numeric_limits<double>::infinity();
    for (int a = 0; a < D; ++a) {
      if (grid_.n[a] >= (grid_.periodic[a] ? 6u : 4u) && grid_.inverse_size[a] > 0.0) w = std::min(w, 1.0 / grid_.inverse_size[a]);
    }
    return w - 0.5 * (cutoff_ + skin_);
  }

  // A cell of a stencil, with the periodic image its particles are seen in.
  struct Adjacent {
    std::uint32_t cell, cells;  // `cells` consecutive cells from `cell` on
    std::uint8_t image;
  };

  // Cells of side >= r_list covering the box (periodic axes) or the particles' extent (open axes).
  struct Grid {
    std::array<std::uint32_t, D> n{};
    std::array<bool, D> periodic{};
    Vec<D> origin, inverse_size;
    std::uint32_t cells = 1;

    // The cell of a position; on periodic axes a position outside the box counts as its image
    // inside. Truncation is the floor for the (usual) positions inside: the slow wrap and
    // floor are for the others.
    std::uint32_t cell_of(const Box<D>& box, const Vec<D>& x) const {
      std::uint32_t c = 0;
      for (int a = D - 1; a >= 0; --a) {
        double s = (x[a] - origin[a]) * inverse_size[a];
        if (!(s >= 0.0 && s < double(n[a]))) [[unlikely]] {
          s = std::floor(((periodic[a] ? box.wrap(x) : x)[a] - origin[a]) * inverse_size[a]);
          s = s > 0.0 ? std::min(s, double(n[a] - 1)) : 0.0;  // NaN too goes to cell 0
        }
        c = c * n[a] + std::min(std::uint32_t(s), n[a] - 1);
      }
      return c;
    }

    // The cells within one cell of `c` (itself included), wrapping on periodic axes, each with
    // the image code of its wrap (0 inside), in increasing cell order. A periodic axis of one or
    // two cells gives a cell more than once, with different images. With `merge`, runs of
    // consecutive cells in one image are joined.
    void stencil(std::uint32_t c, std::vector<Adjacent>& out, bool merge) const {
      std::array<std::uint32_t, D> k{};
      const std::uint32_t c0 = c;
      bool interior = true;
      for (int a = 0; a < D; ++a) {
        k[a] = c % n[a];
        c /= n[a];
        interior = interior && k[a] >= 1 && k[a] + 2 <= n[a];
      }
      out.clear();
      if (merge && interior) {
        // Away from every face: 3^(D-1) runs of three cells along axis 0, in increasing order
        // (the offset on the highest axis varies slowest).
        for (int r = 0; r < (D == 1 ? 1 : D == 2 ? 3 : 9); ++r) {
          long id = long(c0) - 1, stride = n[0];
          for (int a = 1, q = r; a < D; ++a, q /= 3) {
            id += long(q % 3 - 1) * stride;
            stride *= n[a];
          }
          out.push_back({std::uint32_t(id), 3, 0});
        }
        return;
      }
      std::array<int, D> off{};
      off.fill(-1);
      while (true) {
        bool in = true;
        std::uint32_t id = 0;
        unsigned code = 0;
        for (int a = D - 1; a >= 0; --a) {
          long q = long(k[a]) + off[a];
          if (q < 0 || q >= long(n[a])) {
            if (!periodic[a]) {
              in = false;
              break;
            }
            code |= (q < 0 ? 1u : 2u) << (2 * a);  // j seen from i is one period up (+L) or down
            q += q < 0 ? long(n[a]) : -long(n[a]);
          }
          id = id * n[a] + std::uint32_t(q);
        }
        if (in) out.push_back({id, 1, std::uint8_t(code)});
        int a = 0;
        while (a < D && off[a] == 1) off[a++] = -1;
        if (a == D) break;
        ++off[a];
      }
      // Insertion sort: a few cells, mostly in order already.
      for (std::size_t a = 1; a < out.size(); ++a) {
        const Adjacent v = out[a];
        std::size_t b = a;
        for (; b > 0 && (out[b - 1].cell > v.cell || (out[b - 1].cell == v.cell && out[b - 1].image > v.image)); --b) out[b] = out[b - 1];
        out[b] = v;
      }
      if (!merge) return;
      // Runs of consecutive cells seen in the same image: one range of members (one row of
      // three cells an axis apart, unless it wraps), so a third of the cells' loop overhead.
      std::size_t kept = 0;
      for (std::size_t a = 0; a < out.size(); ++a) {
        if (kept > 0 && out[kept - 1].image == out[a].image && out[kept - 1].cell + out[kept - 1].cells == out[a].cell) {
          ++out[kept - 1].cells;
        } else {
          out[kept++] = out[a];
        }
      }
      out.resize(kept);
    }
  };

  // The threads' shares of the particles, bounds_[t] to bounds_[t + 1]. In cell order, whole
  // cells balanced by their work: a cell of k members gathers the candidates of its stencil
  // (about 3^D k where the density is smooth) and each member tests them, so its work is taken
  // as k (k + 2), so that a scene of uneven density (a free expansion) gives each thread about
  // the same work, as balanced_chunk does for the pair loops. Otherwise (not in cell order)
  // equal particle counts. The list itself does not depend on the shares.
  void share_threads(const Grid& grid, std::size_t n, int threads, bool direct) {
    bounds_.assign(std::size_t(threads) + 1, n);
    for (int t = 0; t < threads; ++t) bounds_[std::size_t(t)] = chunk(n, t, threads).first;
    if (!direct || threads == 1) return;
    const auto work = [&](std::size_t c) {
      const std::uint64_t k = cell_start_[c + 1] - cell_start_[c];
      return k * (k + 2);
    };
    std::uint64_t total = 0;
    for (std::size_t c = 0; c < grid.cells; ++c) total += work(c);
    std::uint64_t before = 0;
    int t = 1;
    for (std::size_t c = 0; c < grid.cells && t < threads; ++c) {
      while (t < threads && before * std::uint64_t(threads) >= total * std::uint64_t(t)) bounds_[std::size_t(t++)] = cell_start_[c];
      before += work(c);
    }
    for (; t < threads; ++t) bounds_[std::size_t(t)] = n;
  }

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
      double cells = std::clamp(std::floor(extent / r), 1.0, box.periodic[a] ? 1e6 : max_cells_per_axis);
      g.inverse_size[a] = extent > 0.0 ? cells / extent : 0.0;
      if (split_ && split_->axis == a && !box.periodic[a] && split_->at > lo) {
        // Cells of one side s >= r below the face, as many above as cover the rest.
        const double below = split_->at - lo, n = std::clamp(std::floor(below / r), 1.0, max_cells_per_axis);
        const double side = below / n, above = lo + extent - split_->at;
        cells = n + (above >= 0.0 ? std::max(1.0, std::ceil(above / side)) : 0.0);
        g.inverse_size[a] = 1.0 / side;
      }
      g.n[a] = std::uint32_t(cells);
      g.origin[a] = lo;
      g.cells *= g.n[a];
    }
    return g;
  }

  // A thread's share of the list while it is built: the first `used` entries of j and image.
  // One cache line each: the threads update their `used` at every particle, and two parts in
  // one line made the cores pass it back and forth (the 2-thread build ran slower than 1).
  struct alignas(64) Part {
    LargeVector<std::uint32_t> j;
    LargeVector<std::uint8_t> image;
    std::size_t used = 0;
    void reserve(std::size_t more) {  // room for `more` entries after the used ones
      if (j.size() < used + more) [[unlikely]] grow(used + more);
    }
    // A quarter to spare, not double: the list (and its swapped-out twin) is most of an MD run's
    // memory, and it grows little once the list settles.
    [[gnu::noinline]] void grow(std::size_t size) {
      j.resize(size + size / 4);
      image.resize(j.size());
    }
  };

  // The periodic image of a listed pair: two bits an axis, 0 none, 1 + L, 2 - L, from the plain
  // separation d and its minimum image r. A pair more than one period off (positions far outside
  // the box at a build) sets `far`, and the pair loops fall back on the minimum image.
  std::uint8_t image_code(const Vec<D>& d, const Vec<D>& r, int& far) const {
    unsigned code = 0;
    for (int a = 0; a < D; ++a) {
      if (r[a] == d[a]) continue;
      const unsigned k = r[a] > d[a] ? 1u : 2u;
      code |= k << (2 * a);
      if (d[a] + offset_[std::size_t(k << (2 * a))][a] != r[a]) far = 1;  // not one period: the bits differ
    }
    return std::uint8_t(code);
  }

  // The candidates of one cell's particles, while in cell order: the members of its stencil with
  // indices above the cell's first, in increasing order, their positions (one array an axis,
  // shifted by the image offset so that x_i - position is the pair's separation), indices and
  // image codes. Three slots of padding, far away, past the count.
  struct Candidates {
    std::array<std::vector<double>, D> x;
    std::vector<std::uint32_t> j;
    std::vector<std::uint8_t> image;
    std::size_t count = 0;
    bool ascending = true;  // j non-decreasing (not so where a periodic axis of two cells gives a cell twice)
    bool wraps = false;     // some candidate seen across a periodic face (a nonzero image code)
  };

  // The rows of particles begin..end-1 while all are in cell order and inside the box: a run of
  // cells then holds the indices from its first member to its last (a block of positions), so
  // each cell's candidates are gathered once for all its particles. The stencil's runs are in
  // increasing cell order, so rows come out in increasing j, but for a periodic axis of two
  // cells (one cell twice in the stencil, in two images; at most one of them near): those rows
  // are sorted.
  template <bool Vectorised>
  void list_in_order(const Grid& grid, const double* x, std::size_t begin, std::size_t end, Part& mine, double r2) {
    Candidates c;
    std::vector<Adjacent> around;
    std::uint32_t stencil_of = std::numeric_limits<std::uint32_t>::max();
    std::size_t from = 0;  // c's first candidate above i
    for (std::size_t i = begin; i < end; ++i) {
      if (cell_[i] != stencil_of) {
        grid.stencil(stencil_of = cell_[i], around, true);
        gather(around, x, std::uint32_t(i), c);
        from = 0;
      }
      while (from < c.count && c.j[from] <= i) ++from;
      mine.reserve(c.count - from + 3);  // + 3: the vector path writes whole groups of four
      Vec<D> xi;
      for (int a = 0; a < D; ++a) xi[a] = x[D * i + a];
      std::uint32_t* const out = mine.j.data() + mine.used;
      std::uint8_t* const images = mine.image.data() + mine.used;
      std::size_t hits = 0;
      if constexpr (Vectorised) {
        // Four candidates at a time: their squared distances in one vector, the near ones packed
        // by the comparison's bits (simd::compress); the padding is never near.
        using simd::Double4;
        const Double4 r2v = {r2, r2, r2, r2};
        for (std::size_t k = from; k < c.count; k += 4) {
          Double4 d2 = {};
          for (int a = 0; a < D; ++a) {
            Double4 q;
            std::memcpy(&q, c.x[std::size_t(a)].data() + k, sizeof q);
            const Double4 d = xi[a] - q;
            d2 += d * d;
          }
          const unsigned bits = simd::lanes(d2 < r2v);
          simd::compress(bits, c.image.data() + k, images + hits);
          hits += simd::compress(bits, c.j.data() + k, out + hits);
        }
      } else {
        // Every candidate is written and kept if near (no branch: most are not).
        for (std::size_t k = from; k < c.count; ++k) {
          double d2 = 0.0;
          for (int a = 0; a < D; ++a) {
            const double d = xi[a] - c.x[std::size_t(a)][k];
            d2 += d * d;
          }
          out[hits] = c.j[k];
          images[hits] = c.image[k];
          hits += d2 < r2;
        }
      }
      mine.used += hits;
      if (!c.ascending) sort_row(mine, mine.used - hits);
      start_[i + 1] = mine.used;
      wraps_[i] = c.wraps;
    }
  }
  SPAM_TARGET_AVX2 [[gnu::flatten]] void list_in_order_avx2(const Grid& grid, const double* x, std::size_t begin, std::size_t end,
                                                            Part& mine, double r2) {
#if SPAM_X86_SIMD
    list_in_order<true>(grid, x, begin, end, mine, r2);
#else  // no AVX2 elsewhere (avx2() is off): the plain loop
    list_in_order<false>(grid, x, begin, end, mine, r2);
#endif
  }

  // The candidates (above `first`, the cell's first particle) of a stencil, into c.
  [[gnu::noinline]] void gather(const std::vector<Adjacent>& around, const double* x, std::uint32_t first, Candidates& c) const {
    std::size_t count = 0;
    for (const Adjacent& a : around) count += cell_start_[a.cell + a.cells] - std::min(cell_start_[a.cell + a.cells], std::max(cell_start_[a.cell], first + 1));
    if (c.j.size() < count + 3) {  // grown, never shrunk: once the sizes settle, no allocation
      for (auto& axis : c.x) axis.resize(2 * count + 3);
      c.j.resize(2 * count + 3);
      c.image.resize(2 * count + 3);
    }
    std::array<double* __restrict, D> to;
    for (int b = 0; b < D; ++b) to[std::size_t(b)] = c.x[std::size_t(b)].data();
    std::uint32_t* __restrict const to_j = c.j.data();
    std::uint8_t* __restrict const to_image = c.image.data();
    std::size_t k = 0;
    c.ascending = true;
    c.wraps = false;
    for (const Adjacent& a : around) {
      const std::uint32_t lo = std::max(cell_start_[a.cell], first + 1), hi = cell_start_[a.cell + a.cells];
      c.wraps = c.wraps || (lo < hi && a.image != 0);
      const Vec<D> offset = offset_[a.image];
      const std::uint8_t image = a.image;
      c.ascending = c.ascending && (k == 0 || lo >= hi || lo >= to_j[k - 1]);
      for (std::uint32_t j = lo; j < hi; ++j, ++k) {
        for (int b = 0; b < D; ++b) to[std::size_t(b)][k] = x[D * j + b] - offset[b];
        to_j[k] = j;
        to_image[k] = image;
      }
    }
    for (; k < count + 3; ++k) {  // the padding: far from any particle, and never listed
      for (auto& axis : c.x) axis[k] = 1e150;
      c.j[k] = 0;
      c.image[k] = 0;
    }
    c.count = count;
  }

  // Sorts the last row (from `first` on) of a part by j, its images alongside.
  static void sort_row(Part& p, std::size_t first) {
    std::vector<std::uint64_t> packed;
    for (std::size_t k = first; k < p.used; ++k) packed.push_back(std::uint64_t(p.j[k]) << 8 | p.image[k]);
    std::sort(packed.begin(), packed.end());
    for (std::size_t k = first; k < p.used; ++k) {
      p.j[k] = std::uint32_t(packed[k - first] >> 8);
      p.image[k] = std::uint8_t(packed[k - first] & 0xffu);
    }
  }

  double cutoff_, skin_;
  // The arrays of a particle or a pair each in huge pages where large (large_pages.hpp).
  LargeVector<std::size_t> start_{0};
  LargeVector<std::uint32_t> index_;
  LargeVector<std::uint8_t> image_;                  // the image code of each listed pair
  LargeVector<std::uint8_t> wraps_;                  // per row: some code nonzero (Row::wraps)
  std::array<Vec<D>, std::size_t(1) << (2 * D)> offset_{};  // the offset each code adds to x_i - x_j
  bool exact_images_ = true;
  Box<D> box_;
  // Build scratch, kept so that a build allocates nothing once the sizes settle.
  LargeVector<std::uint32_t> cell_, cell_start_, members_, fill_;  // sort_and_build: fill_ the old order's cells
  std::vector<Part> parts_;
  std::vector<std::size_t> bounds_;  // the threads' shares of the particles (share_threads)
  LargeVector<std::size_t> perm_;  // sort_and_build()'s permutation
  LargeVector<double> x_at_build_;  // the positions of the last build, D a particle
  struct Split {
    int axis;
    double at;
  };
  std::optional<Split> split_;  // split_at(), for the next build
  Grid grid_;            // the cells of the last build, cell_ and cell_start_ their members
  bool direct_ = false;  // the last build's particles in cell order: a cell's members are its index range
  bool inside_ = false;  // the last build's positions all inside the box on its periodic axes
  std::size_t builds_ = 0;
};

/// For the vector pair loops (MD's force loop, SPAM's sums): partners n..n+3 of `row` (i's row of
/// a list whose images are exact, NeighbourList::exact_images), their indices j, separations
/// r = x_i - x_j (xi holding x_i) and squared lengths r2, computed as for_each_neighbour
/// computes them (a row that crosses no periodic face adds no offsets: adding zeros would
/// change no bit). In 2D each partner's (x, y) comes in one 16-byte load (simd::load_pairs).
/// q_i - q_j for four partners j of a per-particle vector q (D values a particle: positions,
/// velocities); in 2D each partner's pair of values in one 16-byte load (simd::load_pairs).
template <int D>
[[gnu::always_inline]] inline void four_differences(const double* __restrict q, const double (&qi)[D], const std::size_t (&j)[4], simd::Double4 (&out)[D]) {
  if constexpr (D == 2) {
    const double* const at[4] = {q + 2 * j[0], q + 2 * j[1], q + 2 * j[2], q + 2 * j[3]};
    simd::Double4 qj[2];
    simd::load_pairs(at, qj[0], qj[1]);
    for (int k = 0; k < D; ++k) out[k] = qi[k] - qj[k];
  } else {
    for (int k = 0; k < D; ++k) out[k] = qi[k] - simd::Double4{q[D * j[0] + k], q[D * j[1] + k], q[D * j[2] + k], q[D * j[3] + k]};
  }
}

template <int D>
[[gnu::always_inline]] inline void four_partners(const double* __restrict x, const double (&xi)[D], const typename NeighbourList<D>::Row& row,
                                                 const Vec<D>* __restrict offset, std::size_t n, std::size_t (&j)[4], simd::Double4 (&r)[D],
                                                 simd::Double4& r2) {
  for (int l = 0; l < 4; ++l) j[l] = row.j[n + std::size_t(l)];
  four_differences<D>(x, xi, j, r);
  if (row.wraps) {
    const Vec<D>* o[4];
    for (int l = 0; l < 4; ++l) o[l] = &offset[row.image[n + std::size_t(l)]];
    for (int k = 0; k < D; ++k) r[k] += simd::Double4{(*o[0])[k], (*o[1])[k], (*o[2])[k], (*o[3])[k]};
  }
  r2 = simd::Double4{};
  for (int k = 0; k < D; ++k) r2 += r[k] * r[k];
}

}  // namespace spam
