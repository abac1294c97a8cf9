// Threads (core/parallel.hpp): for a fixed thread count the rates and whole runs are bitwise
// repeatable; across thread counts they agree to round-off; the neighbour list is the same for
// any thread count. On an MD scene (the Hoover pair potential) and on SPAM scenes (the free
// expansion; Rayleigh-Benard with viscosity, conduction and walls).
#define BOOST_TEST_MODULE threads
#include <boost/test/unit_test.hpp>

#include <omp.h>

#include <random>

#include "spam/app/case_loader.hpp"

using namespace spam;

namespace {

Simulation<2> scene(const std::string& file, const std::vector<std::string>& overrides) {
  return app::build_simulation<2>(app::load_case(std::string(SPAM_SOURCE_DIR) + "/cases/" + file, overrides).root());
}

// The rates of the scene off its lattice (positions nudged, velocities random), with `threads`.
std::vector<double> rates(const std::string& file, const std::vector<std::string>& overrides, int threads) {
  omp_set_num_threads(threads);
  Simulation<2> s = scene(file, overrides);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  for (double& x : s.state.phase_space()) x += u(rng);
  State<2> f(s.state.particles(), s.state.layout());
  s.system.rates(0.0, s.state, f);
  omp_set_num_threads(1);
  return {f.data().begin(), f.data().end()};
}

// The state after `steps` steps with `threads`.
std::vector<double> advance(const std::string& file, const std::vector<std::string>& overrides, int threads, int steps) {
  omp_set_num_threads(threads);
  Simulation<2> s = scene(file, overrides);
  const double dt = s.stages.front().dt;
  for (int k = 0; k < steps; ++k) {
    if (const auto perm = s.system.begin_step(s.state); !perm.empty()) s.integrator->permute(perm);
    s.integrator->step(s.system, s.state, k * dt, dt);
  }
  omp_set_num_threads(1);
  return {s.state.data().begin(), s.state.data().end()};
}

double largest_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double d = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) d = std::max(d, std::abs(a[k] - b[k]));
  return d;
}
double largest(const std::vector<double>& a) {
  double m = 0.0;
  for (const double x : a) m = std::max(m, std::abs(x));
  return m;
}

struct Scene {
  std::string file;
  std::vector<std::string> overrides;
};
const std::vector<Scene> kScenes{
    {"column-md/case.toml", {}},
    {"free-expansion-spam/case.toml", {"particles.columns=32", "particles.rows=32", "box.hi=[32.0, 32.0]"}},
    {"rayleigh-benard/small.toml", {}},
};

}  // namespace

// These scenes have 800-1024 particles: let every thread take a share however small.
struct SmallChunks {
  SmallChunks() { particles_per_thread() = 1; }
  ~SmallChunks() { particles_per_thread() = 2000; }
};
BOOST_TEST_GLOBAL_FIXTURE(SmallChunks);

BOOST_AUTO_TEST_CASE(rates_are_bitwise_repeatable_and_agree_across_thread_counts) {
  for (const Scene& sc : kScenes) {
    const std::vector<double> one = rates(sc.file, sc.overrides, 1);
    const std::vector<double> two = rates(sc.file, sc.overrides, 2), two_again = rates(sc.file, sc.overrides, 2);
    const std::vector<double> three = rates(sc.file, sc.overrides, 3);
    const double d2 = largest_difference(one, two), d3 = largest_difference(one, three), scale = largest(one);
    BOOST_TEST_MESSAGE(sc.file << ": largest rate " << scale << "; 1 vs 2 threads " << d2 << ", 1 vs 3 threads " << d3);
    BOOST_TEST(two == two_again);  // the same sums in the same order
    // Another split of the same sums: round-off, a few ulps of the largest partial sums (each
    // rate sums some tens of pair terms of up to the size of the largest rate).
    BOOST_TEST(d2 <= 1e-13 * scale);
    BOOST_TEST(d3 <= 1e-13 * scale);
  }
}

BOOST_AUTO_TEST_CASE(runs_are_bitwise_repeatable_for_a_thread_count) {
  // 50 steps: neighbour rebuilds and cell-order sorting included. Across thread counts the
  // states then differ by round-off grown by the dynamics over 50 steps (chaotic in the long
  // run: the difference doubles every few time units, so a short run is compared).
  for (const Scene& sc : kScenes) {
    const std::vector<double> a = advance(sc.file, sc.overrides, 2, 50), b = advance(sc.file, sc.overrides, 2, 50);
    const std::vector<double> one = advance(sc.file, sc.overrides, 1, 50);
    const double d = largest_difference(a, one);
    BOOST_TEST_MESSAGE(sc.file << ": after 50 steps, 1 vs 2 threads differ by " << d << " (largest entry " << largest(one) << ")");
    BOOST_TEST(a == b);
    BOOST_TEST(d <= 1e-10 * largest(one));
  }
}

BOOST_AUTO_TEST_CASE(the_neighbour_list_is_the_same_for_any_thread_count) {
  Simulation<2> s = scene("free-expansion-spam/case.toml", {});
  NeighbourList<2> one(3.0, 0.5), two(3.0, 0.5);
  omp_set_num_threads(1);
  one.build(s.system.box(), std::as_const(s.state).x());
  omp_set_num_threads(2);
  two.build(s.system.box(), std::as_const(s.state).x());
  omp_set_num_threads(1);
  BOOST_TEST(one.pairs() == two.pairs());
  bool same = true;
  for (std::size_t i = 0; i < s.state.particles(); ++i) {
    const auto a = one.neighbours(i), b = two.neighbours(i);
    same = same && std::equal(a.begin(), a.end(), b.begin(), b.end());
  }
  BOOST_TEST(same);
}

// Chunks balanced by pairs (parallel.hpp's balanced_chunk, used by every scatter_add over a
// neighbour list): contiguous, covering every particle once, and each thread's work (a particle
// plus its pairs) within one particle's work of an equal share, on rows as uneven as a free
// expansion's (a dense block and an empty rest).
BOOST_AUTO_TEST_CASE(chunks_balanced_by_pairs_split_the_work_evenly) {
  const std::size_t n = 1000;
  std::vector<std::size_t> rows(n + 1, 0);
  std::size_t heaviest = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t pairs = i < 300 ? 40 + i % 7 : i % 3;  // dense first, then sparse
    rows[i + 1] = rows[i] + pairs;
    heaviest = std::max(heaviest, pairs + 1);
  }
  const double total = double(rows[n] + n);
  for (const int threads : {1, 2, 3, 7}) {
    std::size_t next = 0;
    for (int t = 0; t < threads; ++t) {
      const auto [begin, end] = balanced_chunk(rows, t, threads);
      BOOST_TEST(begin == next);
      BOOST_TEST(end >= begin);
      next = end;
      const double work = double(rows[end] + end) - double(rows[begin] + begin);
      BOOST_TEST(std::abs(work - total / threads) <= double(heaviest), "thread " << t << " of " << threads << ": work " << work);
    }
    BOOST_TEST(next == n);
  }
  // Equal chunks would give the first of two threads over 90% of the work: far from balanced.
  const auto [b0, e0] = chunk(n, 0, 2);
  BOOST_TEST(double(rows[e0] + e0 - rows[b0] - b0) > 0.7 * total);
}

// scatter_add's stride: a body that, like a half list's rows, writes only to its rows' own
// entries and those above them gives the same sums with the copies zeroed and added back from
// its first row's entries on as with whole copies, call after call (what a copy holds below
// that point, from an earlier call with other shares, is never read). Random rows on 500
// particles, two entries a particle, with two and three threads.
BOOST_AUTO_TEST_CASE(scatter_add_with_a_stride_gives_the_sums_of_whole_copies) {
  const std::size_t n = 500, stride = 2;
  std::mt19937_64 rng(5);
  std::vector<std::vector<std::size_t>> partners(n);
  std::vector<std::size_t> rows(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t count = i + 1 < n ? rng() % 12 : 0;  // 0 to 11 partners: uneven rows
    for (std::size_t k = 0; k < count; ++k) partners[i].push_back(i + 1 + rng() % (n - i - 1));
    rows[i + 1] = rows[i] + count;
  }
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> start(stride * n);
  for (double& x : start) x = u(rng);
  for (const int threads : {2, 3}) {
    omp_set_num_threads(threads);
    ScatterScratch whole, strided;
    for (int call = 0; call < 3; ++call) {
      const double weight = 1.0 + call;
      const auto body = [&](std::size_t begin, std::size_t end, std::span<double> out) {
        for (std::size_t i = begin; i < end; ++i) {
          for (const std::size_t j : partners[i]) {
            for (std::size_t a = 0; a < stride; ++a) {
              const double f = weight * start[stride * j + a] * start[stride * i + a];
              out[stride * i + a] += f;
              out[stride * j + a] -= f;
            }
          }
        }
      };
      std::vector<double> a = start, b = start;
      // Other shares each call: the rows weighted by call, so that the strided copies hold
      // stale sums below the new first entries.
      std::vector<std::size_t> weighted(rows);
      for (std::size_t i = 0; i <= n; ++i) weighted[i] = rows[i] * std::size_t(call + 1) + (call == 2 ? i * i / 50 : 0);
      scatter_add(n, std::span<double>(a), whole, body, weighted);
      scatter_add(n, std::span<double>(b), strided, body, weighted, stride);
      BOOST_TEST(a == b);
      BOOST_TEST(a != start);
    }
    omp_set_num_threads(1);
  }
}
