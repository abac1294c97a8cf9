// The cell-list + Verlet-skin half list equals brute force (Cabana neighbor_unit_test), in 1, 2
// and 3 D, periodic and open, also after particles have crossed the periodic boundaries, and
// the separations it gives (periodic images fixed at the build) are the minimum images.
#define BOOST_TEST_MODULE neighbour_list
#include <boost/mpl/list.hpp>
#include <boost/test/unit_test.hpp>

#include <random>
#include <set>
#include <utility>

#include "spam/core/neighbour_list.hpp"
#include "spam/core/simd.hpp"
#include "spam/core/system.hpp"

using namespace spam;

namespace {

using Pairs = std::set<std::pair<std::size_t, std::size_t>>;

template <int D>
Pairs brute_force(const Box<D>& box, const Columns<D>& x, double r) {
  Pairs p;
  for (Eigen::Index i = 0; i < x.cols(); ++i)
    for (Eigen::Index j = i + 1; j < x.cols(); ++j)
      if (box.minimum_image(x.col(j) - x.col(i)).norm() < r) p.emplace(i, j);
  return p;
}

// Pairs of the list closer than r now (the list itself holds pairs up to cutoff + skin), by the
// separations the list gives (its periodic images fixed at the build), which must be the
// minimum-image separations of the positions x.
template <int D>
Pairs listed(const NeighbourList<D>& nl, const Box<D>& box, const Columns<D>& x, double r) {
  Pairs p;
  for (Eigen::Index i = 0; i < x.cols(); ++i) {
    const auto row = nl.neighbours(std::size_t(i));
    for (std::size_t k = 0; k < row.size(); ++k) {
      BOOST_REQUIRE(row[k] > i);                      // a half list: each pair once, j > i
      BOOST_REQUIRE(k == 0 || row[k] > row[k - 1]);   // ascending, no duplicates
    }
    std::size_t k = 0;
    nl.for_each_neighbour(std::size_t(i), x.data(), [&](std::uint32_t j, const Vec<D>& sep) {
      BOOST_REQUIRE(j == row[k++]);
      // The same vector as the minimum image, up to the round-off of adding a period (|x| <~ L),
      // wherever either is within r. (Beyond: in a box of two cells the minimum image of a
      // listed pair may flip once it is more than L/2 > r apart on an axis.)
      const Vec<D> exact = box.minimum_image(Vec<D>(x.col(i) - x.col(j)));
      if (sep.norm() < r || exact.norm() < r) BOOST_REQUIRE((sep - exact).norm() <= 1e-13 * box.length().maxCoeff());
      if (sep.norm() < r) p.emplace(i, j);
    });
    BOOST_REQUIRE(k == row.size());
  }
  return p;
}

template <int D>
Box<D> make_box(double length, bool periodic) {
  Box<D> b;
  b.lo = Vec<D>::Constant(-0.5 * length);
  b.hi = Vec<D>::Constant(0.5 * length);
  b.periodic.fill(periodic);
  if (D > 1 && periodic) b.periodic[D - 1] = false;  // mixed: last axis open
  return b;
}

template <int D>
std::size_t particles_for() {
  return D == 1 ? 60 : D == 2 ? 400 : 900;
}

// particles_for<D>() positions, uniform in the box of side `length` about the origin.
template <int D>
Columns<D> random_positions(double length, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-0.5 * length, 0.5 * length);
  Columns<D> x(D, Eigen::Index(particles_for<D>()));
  for (Eigen::Index i = 0; i < x.cols(); ++i)
    for (int a = 0; a < D; ++a) x(a, i) = u(rng);
  return x;
}

// In cell order (as runs keep them) the build gathers each cell's candidates from runs of cells,
// four at a time on the AVX2 path: the same pairs as brute force, on the plain or vector path.
template <int D>
void check_cell_ordered_build(double length, bool periodic, unsigned seed, bool vector) {
  const double cutoff = 1.3, skin = 0.4;
  const Box<D> box = make_box<D>(length, periodic);
  std::mt19937_64 rng(seed);
  const Columns<D> x = random_positions<D>(length, rng);
  NeighbourList<D> nl(cutoff, skin);
  nl.build(box, ConstColumnsMap<D>(x.data(), D, x.cols()));
  const std::vector<std::size_t> perm = nl.cell_order(box, ConstColumnsMap<D>(x.data(), D, x.cols()));
  Columns<D> sorted(D, x.cols());
  for (std::size_t k = 0; k < perm.size(); ++k) sorted.col(Eigen::Index(k)) = x.col(Eigen::Index(perm[k]));
  const bool had = simd::avx2();
  simd::avx2() = vector;
  NeighbourList<D> in_order(cutoff, skin);
  in_order.build(box, ConstColumnsMap<D>(sorted.data(), D, sorted.cols()));
  simd::avx2() = had;
  const Pairs all = brute_force<D>(box, sorted, cutoff + skin);
  BOOST_TEST(listed<D>(in_order, box, sorted, cutoff + skin) == all, "vector path " << vector);
  BOOST_TEST(all.size() > x.cols() / 4);  // the test is not vacuous
}

template <int D>
void check_against_brute_force(double length, bool periodic, unsigned seed) {
  const double cutoff = 1.3, skin = 0.4;
  const Box<D> box = make_box<D>(length, periodic);
  std::mt19937_64 rng(seed);
  Columns<D> x = random_positions<D>(length, rng);
  const std::size_t n = std::size_t(x.cols());

  NeighbourList<D> nl(cutoff, skin);
  nl.build(box, ConstColumnsMap<D>(x.data(), D, x.cols()));
  BOOST_TEST(!nl.needs_rebuild(ConstColumnsMap<D>(x.data(), D, x.cols())));
  // At the build the list holds exactly the pairs within cutoff + skin.
  const Pairs all = brute_force<D>(box, x, cutoff + skin);
  BOOST_TEST(listed<D>(nl, box, x, cutoff + skin) == all);
  BOOST_TEST(all.size() > n / 4);  // the test is not vacuous

  // Move every particle by less than skin/2, drifting outwards so that many leave the box on
  // the periodic axes. Moved continuously like this (as a run moves them between rebuilds), the
  // list must still find every pair within the cutoff, without a rebuild.
  std::uniform_real_distribution<double> step(-1.0, 1.0);
  Columns<D> moved = x, wrapped = x;
  std::size_t crossed = 0;
  for (Eigen::Index i = 0; i < x.cols(); ++i) {
    Vec<D> d;
    for (int a = 0; a < D; ++a) d[a] = step(rng);
    d = 0.49 * skin * d.normalized();
    for (int a = 0; a < D; ++a) d[a] = std::copysign(d[a], x(a, i));  // outwards
    moved.col(i) = x.col(i) + d;
    wrapped.col(i) = box.wrap(moved.col(i));
    for (int a = 0; a < D; ++a) crossed += wrapped(a, i) != moved(a, i);
  }
  if (periodic) BOOST_TEST(crossed > 0);
  const auto map = [](const Columns<D>& c) { return ConstColumnsMap<D>(c.data(), D, c.cols()); };
  BOOST_TEST(!nl.needs_rebuild(map(moved)));
  BOOST_TEST(listed<D>(nl, box, moved, cutoff) == brute_force<D>(box, moved, cutoff));

  // Wrapped back into the box (as the run loop does at a rebuild), the pairs' fixed images no
  // longer hold: the list must ask to be rebuilt, and the rebuild is right.
  BOOST_TEST(nl.needs_rebuild(map(wrapped)) == (crossed > 0));
  nl.build(box, map(wrapped));
  BOOST_TEST(listed<D>(nl, box, wrapped, cutoff + skin) == brute_force<D>(box, wrapped, cutoff + skin));

  // Built from positions outside the box (a rebuild within a step, unwrapped), the list is right
  // as well, for those positions.
  nl.build(box, map(moved));
  BOOST_TEST(listed<D>(nl, box, moved, cutoff + skin) == brute_force<D>(box, moved, cutoff + skin));

  // One particle further than skin/2, the others where they were: no pair has closed by more
  // than 0.6 skin, so the list still holds every pair within the cutoff and asks for no rebuild
  // (the pair criterion, NeighbourList::staleness; LAMMPS's "any particle past skin/2" would).
  // Its nearest particle of those the list left out (beyond r_list at the build) moved to within
  // the cutoff of it: the list lacks a pair within the cutoff, and must ask to be rebuilt, and
  // the rebuild is right.
  const Columns<D> at_build = moved;
  Vec<D> jump = Vec<D>::Zero();
  jump[0] = 0.6 * skin;
  moved.col(0) += jump;
  BOOST_TEST(nl.max_displacement(map(moved)) > 0.5 * skin);
  BOOST_TEST(!nl.needs_rebuild(map(moved)));
  BOOST_TEST(listed<D>(nl, box, moved, cutoff) == brute_force<D>(box, moved, cutoff));
  const auto far = [&](Eigen::Index k) { return box.minimum_image(Vec<D>(at_build.col(k) - at_build.col(0))).norm(); };
  Eigen::Index nearest = -1;
  for (Eigen::Index j = 1; j < x.cols(); ++j) {
    if (far(j) > cutoff + skin && (nearest < 0 || far(j) < far(nearest))) nearest = j;
  }
  if (nearest < 0) return;  // a box of about 2 r_list: every particle is listed with particle 0
  const Vec<D> from = box.minimum_image(Vec<D>(at_build.col(nearest) - at_build.col(0)));
  moved.col(nearest) = moved.col(0) + 0.9 * cutoff * from.normalized();
  BOOST_TEST(nl.needs_rebuild(map(moved)));
  nl.build(box, map(moved));
  BOOST_TEST(listed<D>(nl, box, moved, cutoff + skin) == brute_force<D>(box, moved, cutoff + skin));
}

// The pair criterion against brute force: random displacements with a fast tail (a few
// particles moved 0.55 to 1.05 skin or 1.2 to 2.2 skin, the others up to 0.1, 0.2 or 0.3 skin), in 1, 2 and 3 D,
// periodic and open.
// staleness() must bound g_ij = (r_list - r_ij + |d_i - d_j|) / 2 for every pair the list left
// out (r_ij its distance at the build, or a period less it for the other images of a listed
// pair; checked over all pairs, computed here from the build positions alone); wherever it says
// the list is fresh, the list must hold every pair within the cutoff (brute force); and it must
// spare rebuilds that the fastest particle alone would have asked for (else the test is of
// nothing new), and some that the sum |d_i| + |d_j| of a near pair would have (the difference
// of the displacements and the pair's own distance at work).
template <int D>
void check_pair_criterion(double length, bool periodic, unsigned seed) {
  const double cutoff = 1.3, skin = 0.4;
  const Box<D> box = make_box<D>(length, periodic);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-0.5 * length, 0.5 * length), unit(-1.0, 1.0);
  const std::size_t n = particles_for<D>();
  Columns<D> x(D, Eigen::Index(n));
  for (Eigen::Index i = 0; i < x.cols(); ++i)
    for (int a = 0; a < D; ++a) x(a, i) = u(rng);
  const auto map = [](const Columns<D>& c) { return ConstColumnsMap<D>(c.data(), D, c.cols()); };
  int fresh = 0, spared = 0, stale = 0, beyond_sums = 0;
  for (int trial = 0; trial < 40; ++trial) {
    NeighbourList<D> nl(cutoff, skin);
    nl.build(box, map(x));
    Columns<D> moved = x;
    std::vector<double> d(n);
    const int fast = 1 + trial % 4;  // particles in the tail
    for (Eigen::Index i = 0; i < x.cols(); ++i) {
      Vec<D> step;
      for (int a = 0; a < D; ++a) step[a] = unit(rng);
      // the tail between 0.55 and 1.05 skin: past skin/2, and sometimes past a pair's skin
      // (or, every other trial, between 1.2 and 2.2 skin: the pairs' own criterion is stale only
      // once a pair has nearly closed its gap)
      const double tail = trial % 2 ? 1.7 + 0.5 * unit(rng) : 0.8 + 0.25 * unit(rng);
      step = (i < fast ? tail * skin : 0.1 * skin * (1.0 + trial % 3) * std::abs(unit(rng))) * step.normalized();
      moved.col(i) += step;
      d[std::size_t(i)] = step.norm();
    }
    const double bound = nl.staleness(map(moved));
    double worst = 0.0, sums = 0.0;  // the largest g_ij; the largest (|d_i| + |d_j|) / 2 of pairs that could have met
    double period = std::numeric_limits<double>::infinity();
    for (int a = 0; a < D; ++a) {
      if (periodic) period = std::min(period, box.length()[a]);
    }
    const double r_list = cutoff + skin;
    for (Eigen::Index i = 0; i < x.cols(); ++i)
      for (Eigen::Index j = i + 1; j < x.cols(); ++j) {
        const double r = box.minimum_image(Vec<D>(x.col(j) - x.col(i))).norm();
        const double gap = r >= r_list ? r : period - r;
        const double apart = (Vec<D>(moved.col(i) - x.col(i)) - Vec<D>(moved.col(j) - x.col(j))).norm();
        if (std::isfinite(gap)) worst = std::max(worst, 0.5 * (r_list - gap + apart));
        const double closed = d[std::size_t(i)] + d[std::size_t(j)];
        if (r < r_list + closed) sums = std::max(sums, 0.5 * closed);
      }
    // Round-off: the list's build positions and differences are summed in another order, and a
    // pair within 1e-12 of r_list counts there as left out (a larger g_ij, never a smaller one).
    BOOST_TEST(bound >= worst - 1e-12);
    beyond_sums += bound <= 0.5 * skin && sums > 0.5 * skin;
    const double largest = nl.max_displacement(map(moved));
    BOOST_TEST(bound <= largest);
    // Handed more particles than those past the floor (as Verlet's kick may: every 300th here,
    // besides), the bound is the same, bit for bit: a pair's sum is counted from its faster side.
    if (largest > 0.5 * skin) {
      const auto displaced = [&](std::size_t i) { return std::array<Vec<D>, 1>{Vec<D>(moved.col(Eigen::Index(i)) - x.col(Eigen::Index(i)))}; };
      std::vector<std::uint32_t> more;
      for (std::size_t i = 0; i < n; ++i) {
        if (displaced(i)[0].squaredNorm() > 0.99 * 0.25 * skin * skin || i % 300 == 0) more.push_back(std::uint32_t(i));
      }
      const std::array<double, 1> handed = nl.template staleness<1>(std::array<double, 1>{largest}, std::array<double, 1>{0.5 * skin}, more, displaced);
      BOOST_TEST(handed[0] == bound);
    }
    if (nl.needs_rebuild(map(moved))) {
      ++stale;
      continue;
    }
    ++fresh;
    spared += nl.max_displacement(map(moved)) > 0.5 * skin;
    BOOST_TEST(listed<D>(nl, box, moved, cutoff) == brute_force<D>(box, moved, cutoff));
  }
  BOOST_TEST_MESSAGE("pair criterion: " << fresh << " fresh (" << spared << " past skin/2, " << beyond_sums << " past the sums), " << stale << " stale");
  BOOST_TEST(spared > 5);
  BOOST_TEST(beyond_sums > 2);
  BOOST_TEST(stale > 5);
}

template <int D>
struct Dim {
  static constexpr int value = D;
};
using Dims = boost::mpl::list<Dim<1>, Dim<2>, Dim<3>>;

}  // namespace

BOOST_AUTO_TEST_CASE_TEMPLATE(equals_brute_force_open, T, Dims) {
  check_against_brute_force<T::value>(T::value == 1 ? 40.0 : T::value == 2 ? 20.0 : 10.0, false, 1);
}

BOOST_AUTO_TEST_CASE_TEMPLATE(equals_brute_force_periodic, T, Dims) {
  check_against_brute_force<T::value>(T::value == 1 ? 40.0 : T::value == 2 ? 20.0 : 10.0, true, 2);
}

// Boxes of two and three cells per axis, where the 3^D cell stencil wraps onto itself.
BOOST_AUTO_TEST_CASE_TEMPLATE(pair_criterion_open, T, Dims) {
  check_pair_criterion<T::value>(T::value == 1 ? 40.0 : T::value == 2 ? 20.0 : 14.0, false, 5);
}

BOOST_AUTO_TEST_CASE_TEMPLATE(pair_criterion_periodic, T, Dims) {
  check_pair_criterion<T::value>(T::value == 1 ? 40.0 : T::value == 2 ? 20.0 : 14.0, true, 6);
}

// A decomposed domain's build (core/domain.hpp): with a cell face at q on the open highest axis
// (NeighbourList::split_at), the sort puts every particle below q before every one above it (the
// ghosts then follow a rank's own particles), the list is still brute force's, and with the rows
// from the first particle above q emptied (keep_rows) it holds exactly the pairs with a particle
// below q: each pair among those above is another rank's.
BOOST_AUTO_TEST_CASE_TEMPLATE(split_build_puts_the_far_side_last, T, Dims) {
  constexpr int D = T::value;
  const double cutoff = 1.3, skin = 0.4, length = D == 1 ? 40.0 : D == 2 ? 20.0 : 10.0;
  Box<D> box = make_box<D>(length, true);
  box.periodic[D - 1] = false;
  std::mt19937_64 rng(9);
  const Columns<D> x = random_positions<D>(length, rng);
  for (const double q : {0.1 * length, -0.13 * length}) {  // two faces; without the split, cells straddle them
    NeighbourList<D> nl(cutoff, skin);
    nl.split_at(D - 1, q);
    Columns<D> sorted = x;
    nl.sort_and_build(box, ConstColumnsMap<D>(x.data(), D, x.cols()), [&](std::span<const std::size_t> perm) {
      for (std::size_t k = 0; k < perm.size(); ++k) sorted.col(Eigen::Index(k)) = x.col(Eigen::Index(perm[k]));
      return ConstColumnsMap<D>(sorted.data(), D, sorted.cols());
    });
    std::size_t below = 0;
    while (below < std::size_t(sorted.cols()) && sorted(D - 1, Eigen::Index(below)) < q) ++below;
    for (std::size_t k = below; k < std::size_t(sorted.cols()); ++k) BOOST_REQUIRE(sorted(D - 1, Eigen::Index(k)) >= q);
    BOOST_TEST(below > 0u);
    BOOST_TEST(below < std::size_t(sorted.cols()));
    const Pairs all = brute_force<D>(box, sorted, cutoff + skin);
    BOOST_TEST(listed<D>(nl, box, sorted, cutoff + skin) == all);
    nl.keep_rows(below);
    Pairs mine;
    for (const auto& [i, j] : all)
      if (i < below) mine.emplace(i, j);
    BOOST_TEST(listed<D>(nl, box, sorted, cutoff + skin) == mine);
    BOOST_TEST(mine.size() < all.size());  // some pairs lie wholly above q: the emptying is seen
  }
}

BOOST_AUTO_TEST_CASE_TEMPLATE(small_periodic_boxes, T, Dims) {
  check_against_brute_force<T::value>(2.0 * 1.7 + 0.01, true, 3);
  check_against_brute_force<T::value>(3.0 * 1.7 + 0.01, true, 4);
}

// The cell-ordered build on the boxes above, on the plain path and (a case of its own, reported
// skipped without AVX2 by its precondition) the vector path.
template <int D>
void check_cell_ordered_builds(bool vector) {
  const double length = D == 1 ? 40.0 : D == 2 ? 20.0 : 10.0;
  check_cell_ordered_build<D>(length, false, 1, vector);
  check_cell_ordered_build<D>(length, true, 2, vector);
  check_cell_ordered_build<D>(2.0 * 1.7 + 0.01, true, 3, vector);
  check_cell_ordered_build<D>(3.0 * 1.7 + 0.01, true, 4, vector);
}

BOOST_AUTO_TEST_CASE(cell_ordered_build_equals_brute_force) {
  check_cell_ordered_builds<1>(false);
  check_cell_ordered_builds<2>(false);
  check_cell_ordered_builds<3>(false);
}

BOOST_AUTO_TEST_CASE(cell_ordered_build_equals_brute_force_on_the_vector_path,
                     *boost::unit_test::precondition([](boost::unit_test::test_unit_id) {
                       return boost::test_tools::assertion_result(simd::avx2_supported());
                     })) {
  check_cell_ordered_builds<1>(true);
  check_cell_ordered_builds<2>(true);
  check_cell_ordered_builds<3>(true);
}

BOOST_AUTO_TEST_CASE(periodic_box_shorter_than_twice_the_list_radius_is_refused) {
  NeighbourList<2> nl(1.0, 0.3);
  BOOST_CHECK_THROW(nl.check_box(make_box<2>(2.5, true)), std::invalid_argument);
  BOOST_CHECK_NO_THROW(nl.check_box(make_box<2>(2.6, true)));
}

// cell_order is a permutation that leaves particles sorted by cell: neighbours near in memory.
BOOST_AUTO_TEST_CASE(cell_order_is_a_sorting_permutation) {
  const Box<2> box = make_box<2>(20.0, true);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  Columns<2> x(2, 500);
  for (Eigen::Index i = 0; i < x.cols(); ++i) x.col(i) = Vec<2>(u(rng), u(rng));
  NeighbourList<2> nl(1.0, 0.3);
  const auto perm = nl.cell_order(box, ConstColumnsMap<2>(x.data(), 2, x.cols()));
  std::vector<std::size_t> sorted = perm;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t k = 0; k < sorted.size(); ++k) BOOST_REQUIRE(sorted[k] == k);
  // Consecutive particles in cell order are close: mean step far below the box size.
  double step = 0.0;
  for (std::size_t k = 1; k < perm.size(); ++k)
    step += box.minimum_image(x.col(Eigen::Index(perm[k])) - x.col(Eigen::Index(perm[k - 1]))).norm();
  BOOST_TEST(step / double(perm.size() - 1) < 4.0);
}

// A separation many periods long (a corrupted checkpoint, a particle shot across the box) is
// reduced at once, to the same image the short loop gives.
BOOST_AUTO_TEST_CASE(minimum_image_of_far_separations) {
  Box<2> box;
  box.lo = Vec<2>(0.0, 0.0);
  box.hi = Vec<2>(10.0, 10.0);
  box.periodic = {true, false};
  const Vec<2> d = box.minimum_image(Vec<2>(1e300, 3.0));
  BOOST_TEST(std::abs(d[0]) <= 5.0);
  BOOST_TEST(d[1] == 3.0);
  BOOST_TEST(box.minimum_image(Vec<2>(123.5, 0.0))[0] == 3.5, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(box.minimum_image(Vec<2>(-46.0, 0.0))[0] == 4.0, boost::test_tools::tolerance(1e-12));
}
