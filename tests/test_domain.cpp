// The domain decomposition's geometry (core/domain.hpp), in one process: P threads stand in for P
// ranks, exchanging through shared mailboxes (a Communicator of the test's own), so that every
// grid can be tried without MPI. Against brute force over the whole set of random particles in a
// box periodic on some axes: every pair within the cutoff is found exactly once over all ranks
// (own with own, or own with a ghost; never twice, never a ghost with a ghost), on slabs and on
// grids of 2 x 2, 3 x 2, 2 x 2 x 2 and 3 x 3 x 2 bricks; and the ghosts' sums reach their owners
// (reverse) and the owners' values their ghosts (forward), however many stages a ghost came
// through. The grid spam-run chooses by itself is checked on the cases its comment names.
#define BOOST_TEST_MODULE domain
#include <boost/test/unit_test.hpp>

#include <atomic>
#include <barrier>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <thread>

#include "spam/core/domain.hpp"

using namespace spam;

namespace {

// P "ranks" as threads. Each collective call leaves its data in the caller's mailbox, waits for
// all, reads what it needs, and waits again before the mailboxes are reused.
class Threads {
 public:
  explicit Threads(int p) : p_(p), sync_(p), box_(std::size_t(p)) {}
  struct Mail {
    std::vector<double> values;
    std::vector<std::vector<double>> to;  // by destination
    int dest = -1;
  };
  int p_;
  std::barrier<> sync_;
  std::vector<Mail> box_;
  std::atomic<bool> broken{false};  // a message that met no matching receive (no Boost.Test macros off the main thread)
};

class ThreadComm final : public Communicator {
 public:
  ThreadComm(Threads& t, int rank) : t_(t), rank_(rank) {}
  int rank() const override { return rank_; }
  int size() const override { return t_.p_; }
  void sum(std::span<double> v) override { reduce(v, [](double a, double b) { return a + b; }); }
  void max(std::span<double> v) override { reduce(v, [](double a, double b) { return std::max(a, b); }); }
  void shift(int to, std::span<const double> out, int from, std::span<double> in) override {
    std::vector<double> got;
    exchange(to, out, from, got);
    if (got.size() != in.size()) t_.broken = true;
    std::copy_n(got.begin(), std::min(got.size(), in.size()), in.begin());
  }
  void shift(int to, std::span<const double> out, int from, std::vector<double>& in) override { exchange(to, out, from, in); }
  std::vector<std::vector<double>> all_to_all(const std::vector<std::vector<double>>& out) override {
    mine().to = out;
    t_.sync_.arrive_and_wait();
    std::vector<std::vector<double>> in(std::size_t(t_.p_));
    for (int r = 0; r < t_.p_; ++r) in[std::size_t(r)] = t_.box_[std::size_t(r)].to[std::size_t(rank_)];
    t_.sync_.arrive_and_wait();
    return in;
  }
  std::vector<double> gather(std::span<const double> values, int root) override {
    mine().values.assign(values.begin(), values.end());
    t_.sync_.arrive_and_wait();
    std::vector<double> all;
    if (rank_ == root)
      for (const auto& m : t_.box_) all.insert(all.end(), m.values.begin(), m.values.end());
    t_.sync_.arrive_and_wait();
    return all;
  }

 private:
  Threads::Mail& mine() { return t_.box_[std::size_t(rank_)]; }
  template <class Op>
  void reduce(std::span<double> v, Op op) {
    mine().values.assign(v.begin(), v.end());
    t_.sync_.arrive_and_wait();
    for (std::size_t k = 0; k < v.size(); ++k) {
      double r = t_.box_[0].values[k];
      for (int q = 1; q < t_.p_; ++q) r = op(r, t_.box_[std::size_t(q)].values[k]);
      v[k] = r;
    }
    t_.sync_.arrive_and_wait();
  }
  // Sends `out` to `to` (none where -1) and takes what `from` sent here (nothing where -1).
  void exchange(int to, std::span<const double> out, int from, std::vector<double>& in) {
    mine().values.assign(out.begin(), out.end());
    mine().dest = to;
    t_.sync_.arrive_and_wait();
    in.clear();
    if (from >= 0) {
      const Threads::Mail& m = t_.box_[std::size_t(from)];
      if (m.dest != rank_) t_.broken = true;  // the sender meant it for another rank
      in = m.values;
    }
    t_.sync_.arrive_and_wait();
  }
  Threads& t_;
  int rank_;
};

using IdPair = std::pair<std::int64_t, std::int64_t>;

template <int D>
struct Scene {
  Box<D> box;
  State<D> y;
  Particles p;
};

// n random particles in [0, L)^D, periodic on the axes `periodic` says.
template <int D>
Scene<D> scene(std::size_t n, const Vec<D>& length, std::array<bool, D> periodic, unsigned seed) {
  Scene<D> s;
  s.box.lo = Vec<D>::Zero();
  s.box.hi = length;
  for (int a = 0; a < D; ++a) s.box.periodic[a] = periodic[std::size_t(a)];
  s.y = State<D>(n, StateLayout{});
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < D; ++a) s.y.x()(a, Eigen::Index(i)) = u(rng) * length[a];
  s.p.id.resize(n);
  s.p.group.assign(n, 0);
  s.p.group_names = {"all"};
  for (std::size_t i = 0; i < n; ++i) s.p.id[i] = std::int64_t(i);
  return s;
}

template <int D>
std::set<IdPair> brute_force(const Scene<D>& s, double cutoff) {
  std::set<IdPair> pairs;
  const std::size_t n = s.y.particles();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      if (s.box.minimum_image(s.y.x().col(Eigen::Index(j)) - s.y.x().col(Eigen::Index(i))).norm() < cutoff) pairs.emplace(i, j);
  return pairs;
}

struct Outcome {
  std::multiset<IdPair> pairs;  // every rank's, own with own and own with ghost
  std::size_t ghost_ghost = 0;  // pairs of two ghosts within the cutoff (the rows a rank empties)
  std::size_t ghosts = 0;
  bool sums_ok = true, copies_ok = true, messages_ok = true;
};

// Cuts the scene on `grid` over as many threads and collects what each rank would list: the
// pairs within the cutoff among its own particles and between them and its ghosts, found by
// brute force in the rank's list box (open on the cut axes, where the ghosts carry shifted
// positions). Then each ghost sends 1 and its id back (reverse): an owner must receive, for
// each pair with a ghost of it, exactly its count; and forward writes the owners' ids into the
// ghosts.
template <int D>
Outcome run(const Scene<D>& whole, const typename Domain<D>::Grid& grid, double cutoff, double halo) {
  const int p = Domain<D>::domains(grid);
  Threads threads(p);
  Outcome out;
  std::mutex lock;
  std::vector<std::thread> ranks;
  for (int r = 0; r < p; ++r) {
    ranks.emplace_back([&, r] {
      auto comm = std::make_shared<ThreadComm>(threads, r);
      Domain<D> domain(comm, whole.box, grid, whole.box.lo, whole.box.hi, cutoff, halo);
      State<D> y = whole.y;
      Particles q = whole.p;
      domain.distribute(y, q, whole.box);
      domain.migrate(y, q, whole.box);
      domain.add_ghosts(y, q);
      const Box<D> list = domain.list_box(whole.box);
      const std::size_t own = domain.owned(), n = y.particles();
      std::multiset<IdPair> mine;
      std::size_t gg = 0;
      std::vector<double> partners(n, 0.0);  // pairs each particle is in, as the rank lists them
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = i + 1; j < n; ++j) {
          if (!(list.minimum_image(y.x().col(Eigen::Index(j)) - y.x().col(Eigen::Index(i))).norm() < cutoff)) continue;
          if (i >= own) {
            ++gg;
            continue;
          }
          mine.emplace(std::min(q.id[i], q.id[j]), std::max(q.id[i], q.id[j]));
          partners[i] += 1.0;
          partners[j] += 1.0;
        }
      // Reverse: the ghosts' counts to their owners. Each owner's total over the ranks must be
      // its number of pairs, counted once each (checked against brute force below).
      domain.reverse(std::span<double>(partners), 1);
      bool sums = true;
      for (std::size_t i = own; i < n; ++i) sums = sums && partners[i] == 0.0;  // cleared
      // Forward: the owners' ids into their ghosts.
      std::vector<double> ids(n, -1.0);
      for (std::size_t i = 0; i < own; ++i) ids[i] = double(q.id[i]);
      domain.forward(std::span<double>(ids), 1);
      bool copies = true;
      for (std::size_t i = own; i < n; ++i) copies = copies && ids[i] == double(q.id[i]);
      std::vector<double> counts;  // (id, pairs) of the own particles
      for (std::size_t i = 0; i < own; ++i) counts.insert(counts.end(), {double(q.id[i]), partners[i]});
      const std::vector<double> all = comm->gather(counts, 0);
      std::lock_guard<std::mutex> g(lock);
      out.pairs.insert(mine.begin(), mine.end());
      out.ghost_ghost += gg;
      out.ghosts += n - own;
      out.sums_ok = out.sums_ok && sums;
      out.copies_ok = out.copies_ok && copies;
      if (r == 0) {
        std::map<std::int64_t, double> per;
        for (std::size_t k = 0; k < all.size(); k += 2) per[std::int64_t(all[k])] += all[k + 1];
        std::map<std::int64_t, double> expected;
        for (const auto& [a, b] : brute_force(whole, cutoff)) {
          expected[a] += 1.0;
          expected[b] += 1.0;
        }
        out.sums_ok = out.sums_ok && per.size() == whole.y.particles();  // each particle owned once
        for (const auto& [id, c] : per) out.sums_ok = out.sums_ok && c == (expected.count(id) ? expected[id] : 0.0);
      }
    });
  }
  for (auto& t : ranks) t.join();
  out.messages_ok = !threads.broken;
  return out;
}

template <int D>
void check_grid(const Scene<D>& s, const typename Domain<D>::Grid& grid, double cutoff, double halo) {
  BOOST_TEST_CONTEXT("grid " << Domain<D>::name(grid)) {
    const std::set<IdPair> want = brute_force(s, cutoff);
    const Outcome got = run(s, grid, cutoff, halo);
    // Exactly once each: the multiset of every rank's pairs is the set of all pairs.
    BOOST_TEST(got.pairs.size() == want.size());
    BOOST_TEST((std::set<IdPair>(got.pairs.begin(), got.pairs.end()) == want));
    BOOST_TEST(got.sums_ok);
    BOOST_TEST(got.copies_ok);
    BOOST_TEST(got.messages_ok);
    BOOST_TEST_MESSAGE(Domain<D>::name(grid) << ": " << want.size() << " pairs, " << got.ghosts << " ghosts, " << got.ghost_ghost
                                             << " ghost pairs left out");
  }
}

}  // namespace

// 2D, periodic on both axes and on one: slabs on either axis and bricks, with two domains on an
// axis (the same rank above and below) and three (distinct).
BOOST_AUTO_TEST_CASE(every_pair_once_in_2d) {
  const double cutoff = 1.5, halo = 1.8;
  const Scene<2> periodic = scene<2>(1500, Vec<2>(12.0, 11.0), {true, true}, 1);
  for (const Domain<2>::Grid& g : {Domain<2>::Grid{1, 3}, {3, 1}, {2, 2}, {3, 2}, {2, 3}, {3, 3}, {4, 3}}) check_grid(periodic, g, cutoff, halo);
  const Scene<2> half_open = scene<2>(1500, Vec<2>(12.0, 11.0), {true, false}, 2);
  for (const Domain<2>::Grid& g : {Domain<2>::Grid{3, 2}, {2, 3}}) check_grid(half_open, g, cutoff, halo);
}

// 3D: the 13 neighbours of the half shell through three stages.
BOOST_AUTO_TEST_CASE(every_pair_once_in_3d) {
  const double cutoff = 1.5, halo = 1.8;
  const Scene<3> periodic = scene<3>(3000, Vec<3>(11.0, 10.0, 12.0), {true, true, true}, 3);
  for (const Domain<3>::Grid& g : {Domain<3>::Grid{2, 2, 2}, {3, 3, 2}, {2, 3, 3}, {1, 3, 2}, {4, 1, 1}}) check_grid(periodic, g, cutoff, halo);
  const Scene<3> open = scene<3>(3000, Vec<3>(11.0, 10.0, 12.0), {false, true, false}, 4);
  check_grid(open, Domain<3>::Grid{2, 3, 2}, cutoff, halo);
}

// The grid spam-run takes where --grid is not given: the fewest ghosts a rank (the sum over the
// cut axes of a domain's face), slabs on the highest axis counted half, the fewer axes cut on a
// tie, only the periodic axes where there are any and they are long enough.
BOOST_AUTO_TEST_CASE(the_chosen_grid) {
  Box<2> square;
  square.hi = Vec<2>(100.0, 100.0);
  square.periodic = {true, true};
  const Vec<2> extent = square.length();
  using G2 = Domain<2>::Grid;
  BOOST_TEST((Domain<2>::choose_grid(square, extent, 2, 3.1) == G2{1, 2}));    // slabs on y
  BOOST_TEST((Domain<2>::choose_grid(square, extent, 16, 3.1) == G2{1, 16}));  // slabs 50 against 4 x 4's 25 + 25: a tie
  BOOST_TEST((Domain<2>::choose_grid(square, extent, 64, 3.1) == G2{8, 8}));   // 12.5 + 12.5 against 16 x 4's 25 + 6.25 (slabs too thin)
  BOOST_TEST((Domain<2>::choose_grid(square, extent, 12, 3.1) == G2{1, 12}));  // slabs' 50 against 4 x 3's 33.3 + 25
  BOOST_TEST((Domain<2>::choose_grid(square, extent, 36, 3.1) == G2{6, 6}));   // 16.7 + 16.7 against 9 x 4's 25 + 11.1 (slabs 2.8 wide)
  Box<2> wide = square;
  wide.hi = Vec<2>(400.0, 100.0);
  BOOST_TEST((Domain<2>::choose_grid(wide, wide.length(), 3, 3.1) == G2{3, 1}));  // y under half of x
  Box<2> channel = square;
  channel.periodic = {true, false};
  BOOST_TEST((Domain<2>::choose_grid(channel, extent, 4, 3.1) == G2{4, 1}));  // the periodic axis alone
  Box<2> narrow = channel;
  narrow.hi = Vec<2>(6.0, 100.0);
  BOOST_TEST((Domain<2>::choose_grid(narrow, narrow.length(), 4, 3.1) == G2{1, 4}));  // too short for two: the open axis
  Box<3> cube;
  cube.hi = Vec<3>::Constant(1058.0);
  cube.periodic = {true, true, true};
  BOOST_TEST((Domain<3>::choose_grid(cube, cube.length(), 1024, 3.1) == Domain<3>::Grid{16, 8, 8}));
  Box<3> fcc5 = cube;
  fcc5.hi = Vec<3>::Constant(8.398);
  BOOST_TEST((Domain<3>::choose_grid(fcc5, fcc5.length(), 4, 3.1) == Domain<3>::Grid{2, 2, 1}));  // slabs 2.1 wide: too thin
  BOOST_CHECK_EXCEPTION(Domain<3>::choose_grid(fcc5, fcc5.length(), 5, 3.1), std::invalid_argument, [](const std::invalid_argument& e) {
    return std::string(e.what()).find("narrower than cutoff + skin") != std::string::npos;
  });
}
