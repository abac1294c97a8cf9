// Google Benchmark micro-benchmarks of the particle engine: the MD pair loops (Eq. 27 in 2D, the
// Lennard-Jones melt in 3D), the SPAM fluid term (Lucy, h = 3), a kernel evaluation, and the
// neighbour-list build, each on a configuration built through the case loader (2D but for the
// melt). Counters: particles/s (particle-steps per second
// of one rate evaluation) and pairs/s (pair evaluations per second: pairs within the cutoff,
// each once per pass of the half list). And whole MD steps at 10^3 and 10^6 particles in turns,
// for the flatness of the time a particle-step. See README.md for the commands and figures.
#include <benchmark/benchmark.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "spam/app/case_loader.hpp"
#include "spam/core/simd.hpp"
#include "spam/sph/kernels.hpp"

using namespace spam;

namespace {

// A periodic 2D triangular lattice of n x n particles at spacing a, its box from y = lo to hi,
// with `terms` (and any [[initial]] blocks), velocity Verlet at dt = 0.01, skin 0.3.
Simulation<2> lattice(int n, double a, double lo, double hi, const std::string& terms) {
  const std::string text = fmt::format(R"(
[case]
name = "bench"
dimension = 2
[particles]
lattice = "triangular"
columns = {0}
rows = {0}
spacing = {1}
bottom = 0.0
[box]
periodic = [true, true]
lo = [0.0, {2}]
hi = [{3}, {4}]
{5}
[neighbour]
skin = 0.3
[integrator]
type = "verlet"
dt = 0.01
[[stages]]
name = "run"
duration = 0.01
thermo_interval = 0.01
)",
                                       n, a, lo, n * a, hi, terms);
  return app::build_simulation<2>(CaseDocument::parse(text, "bench.toml").root());
}

// The lattice at rest, jiggled, with `terms`.
Simulation<2> configuration(int n, double a, const std::string& terms) {
  Simulation<2> s = lattice(n, a, -0.1, n * a * std::sqrt(3.0) / 2.0 - 0.1, terms);
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-0.05 * a, 0.05 * a);
  for (double& x : s.state.data().first(2 * s.state.particles())) x += u(rng);
  s.system.begin_step(s.state);
  return s;
}

// Pairs within `cutoff` in the current neighbour list.
std::size_t pairs_within(const Simulation<2>& s, double cutoff) {
  std::size_t n = 0;
  const auto* nl = s.system.neighbours();
  const auto x = s.state.x();
  for (std::size_t i = 0; i < s.state.particles(); ++i)
    for (const std::uint32_t j : nl->neighbours(i))
      if (s.system.box().minimum_image(Vec<2>(x.col(Eigen::Index(i)) - x.col(j))).norm() < cutoff) ++n;
  return n;
}

void rates(benchmark::State& st, Simulation<2>& s, double cutoff, int passes) {
  State<2> f(s.state.particles(), s.state.layout());
  for (auto _ : st) {
    s.system.rates(0.0, s.state, f);
    benchmark::DoNotOptimize(f.data().data());
  }
  const double evaluations = double(st.iterations());
  st.counters["particles/s"] = benchmark::Counter(evaluations * double(s.state.particles()), benchmark::Counter::kIsRate);
  st.counters["pairs/s"] = benchmark::Counter(evaluations * double(passes) * double(pairs_within(s, cutoff)), benchmark::Counter::kIsRate);
  st.counters["neighbours"] = 2.0 * double(pairs_within(s, cutoff)) / double(s.state.particles());
}

// Hoover's potential (Eq. 27) at the stress-free density sqrt(4/3) (spacing 1): ~6 neighbours.
void BM_pair_hoover(benchmark::State& st) {
  Simulation<2> s = configuration(int(st.range(0)), 1.0, "[[terms]]\ntype = \"pair\"\npotential = \"hoover\"");
  rates(st, s, std::sqrt(2.0), 1);
}
BENCHMARK(BM_pair_hoover)->Arg(70)->Arg(316)->Unit(benchmark::kMillisecond);

// The LAMMPS Lennard-Jones melt's pair loop (benchmarks/lammps/lj3d.toml: 32000 atoms, fcc at
// number density 0.8442, cutoff 2.5, skin 0.3), the lattice jiggled by 5% of its spacing: ~38
// listed partners a particle (half list), 69% of them within the cutoff. Argument 1: the force
// loop's vector path where the processor has AVX2 (as in a run), 0: the plain path.
void BM_pair_lj3d(benchmark::State& st) {
  simd::avx2() = st.range(0) == 1 && simd::avx2_supported();
  const std::string text = R"(
[case]
name = "bench-lj3d"
dimension = 3
[particles]
lattice = "fcc"
cells = [20, 20, 20]
density = 0.8442
[box]
periodic = [true, true, true]
[[terms]]
type = "pair"
potential = "lennard_jones"
epsilon = 1.0
sigma = 1.0
cutoff = 2.5
[neighbour]
skin = 0.3
[integrator]
type = "verlet"
dt = 0.005
[[stages]]
name = "run"
duration = 0.005
thermo_interval = 0.005
)";
  Simulation<3> s = app::build_simulation<3>(CaseDocument::parse(text, "bench.toml").root());
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-0.05 * 1.1877, 0.05 * 1.1877);  // 5% of the nearest-neighbour distance
  for (double& x : s.state.data().first(3 * s.state.particles())) x += u(rng);
  s.system.begin_step(s.state);
  State<3> f(s.state.particles(), s.state.layout());
  for (auto _ : st) {
    s.system.rates(0.0, s.state, f);
    benchmark::DoNotOptimize(f.data().data());
  }
  const auto* nl = s.system.neighbours();
  std::size_t within = 0;
  const auto x = s.state.x();
  for (std::size_t i = 0; i < s.state.particles(); ++i)
    for (const std::uint32_t j : nl->neighbours(i))
      if (s.system.box().minimum_image(Vec<3>(x.col(Eigen::Index(i)) - x.col(j))).norm() < 2.5) ++within;
  const double evaluations = double(st.iterations());
  st.counters["particles/s"] = benchmark::Counter(evaluations * double(s.state.particles()), benchmark::Counter::kIsRate);
  st.counters["pairs/s"] = benchmark::Counter(evaluations * double(within), benchmark::Counter::kIsRate);
  st.counters["listed/s"] = benchmark::Counter(evaluations * double(nl->pairs()), benchmark::Counter::kIsRate);
  st.counters["neighbours"] = 2.0 * double(within) / double(s.state.particles());
  simd::avx2() = simd::avx2_supported();
}
BENCHMARK(BM_pair_lj3d)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

// SPAM, P = rho^2/2, Lucy h = 3 at spacing 1 (~30 neighbours): a density pass and a force pass.
void BM_spam_fluid(benchmark::State& st) {
  Simulation<2> s = configuration(int(st.range(0)), 1.0, "[[terms]]\ntype = \"spam\"\nh = 3.0\n[terms.eos]\ntype = \"polytrope\"");
  rates(st, s, 3.0, 2);
}
BENCHMARK(BM_spam_fluid)->Arg(70)->Arg(316)->Unit(benchmark::kMillisecond);

// The same at h = 2.68 (~25 neighbours, DualSPHysics' dam break's count): per-evaluation cost at
// an equal neighbour count.
void BM_spam_fluid_25(benchmark::State& st) {
  Simulation<2> s = configuration(int(st.range(0)), 1.0, "[[terms]]\ntype = \"spam\"\nh = 2.68\n[terms.eos]\ntype = \"polytrope\"");
  rates(st, s, 2.68, 2);
}
BENCHMARK(BM_spam_fluid_25)->Arg(70)->Arg(316)->Unit(benchmark::kMillisecond);

// The neighbour build alone (cell list + half list), cutoff 3 + skin 0.3 (SPAM's h = 3), or
// sqrt 2 + 0.3 (Eq. 27's MD): second argument 1 with the particles in cell order, as a run's
// rebuilds see them (the run loop re-sorts at each), 0 in the lattice's row order (the general
// path, cell by cell). Third argument: 1 for Eq. 27's radius, 0 for SPAM's.
void BM_neighbour_build(benchmark::State& st) {
  Simulation<2> s = configuration(int(st.range(0)), 1.0, "[[terms]]\ntype = \"spam\"\nh = 3.0\n[terms.eos]\ntype = \"polytrope\"");
  NeighbourList<2> list(st.range(2) ? std::sqrt(2.0) : 3.0, 0.3);
  if (st.range(1)) {
    const std::vector<std::size_t> perm = list.cell_order(s.system.box(), std::as_const(s.state).x());
    s.state.permute(perm);
  }
  for (auto _ : st) list.build(s.system.box(), std::as_const(s.state).x());
  st.counters["particles/s"] = benchmark::Counter(double(st.iterations()) * double(s.state.particles()), benchmark::Counter::kIsRate);
  st.counters["listed"] = double(list.pairs()) / double(s.state.particles());
}
BENCHMARK(BM_neighbour_build)->ArgsProduct({{70, 316}, {1, 0}, {0, 1}})->Unit(benchmark::kMillisecond);

// MD's flatness from 10^3 to 10^6 particles, measured in turns: benchmarks/scaling.py's MD scene
// (Eq. 27 on a periodic triangular lattice, kT = 0.5 Maxwell start, velocity Verlet, dt = 0.01,
// skin 0.3) at 32 x 32 and 1000 x 1000 particles, in one process, stepped as the run loop steps
// them (re-sort at each rebuild, Integrator::advance) in alternating chunks of about a second,
// so that both sizes see the same state of the machine (whose speed drifts by up to 2x within
// minutes). One iteration: 8000 steps of 1024 particles, 20 of 10^6 (three rebuilds), 8000 of
// 1024. Counters: ns a particle-step of each (medians over the iterations) and the median,
// least and largest of the iterations' ratios large / small. One OpenMP thread, whatever
// OMP_NUM_THREADS says: on two, the memory-bound 10^6 steps gain from the second core and the
// cached 1024 ones lose to the threads' synchronisation, and the ratio falls below 1.
// --benchmark_filter=BM_md_flatness (about 1 GB, 1 minute).
Simulation<2> scaling_md(int n) {
  const double row = std::sqrt(3.0) / 2.0;
  Simulation<2> s = lattice(n, 1.0, -0.5 * row, (n - 0.5) * row,
                            "[[terms]]\ntype = \"pair\"\npotential = \"hoover\"\n[[initial]]\ntype = \"maxwell\"\ntemperature = 0.5\nseed = 7");
  if (const auto perm = s.system.begin_step(s.state); !perm.empty()) s.integrator->permute(perm);
  s.integrator->start(s.system, s.state, 0.0, s.stages.front().dt);
  return s;
}

// Wall time of `steps` steps, ns a particle-step.
double step_md(Simulation<2>& s, State<2>& before, int steps) {
  const double dt = s.stages.front().dt;
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; k < steps; ++k) {
    if (const auto perm = s.system.begin_step(s.state); !perm.empty()) {
      s.integrator->permute(perm);
      s.integrator->sync(s.system, s.state, s.time, false);
    }
    if (!s.integrator->advance(s.system, s.state, before, s.time, dt)) throw std::runtime_error("flatness: non-finite step");
    s.time += dt;
  }
  const std::chrono::duration<double, std::nano> took = std::chrono::steady_clock::now() - start;
  return took.count() / (double(steps) * double(s.state.particles()));
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

void BM_md_flatness(benchmark::State& st) {
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  Simulation<2> small = scaling_md(32), large = scaling_md(1000);
  State<2> small_before = small.state, large_before = large.state;
  step_md(small, small_before, 8000);  // past the first rebuilds from the lattice
  step_md(large, large_before, 40);
  std::vector<double> ns_small, ns_large, ratios;
  for (auto _ : st) {
    const double a = step_md(small, small_before, 8000), b = step_md(large, large_before, 20), c = step_md(small, small_before, 8000);
    ns_small.push_back(0.5 * (a + c));
    ns_large.push_back(b);
    ratios.push_back(b / ns_small.back());
  }
  st.counters["ns_1024"] = median(ns_small);
  st.counters["ns_1e6"] = median(ns_large);
  st.counters["ratio"] = median(ratios);
  st.counters["ratio_min"] = *std::min_element(ratios.begin(), ratios.end());
  st.counters["ratio_max"] = *std::max_element(ratios.begin(), ratios.end());
  omp_set_num_threads(threads);
}
BENCHMARK(BM_md_flatness)->Iterations(16)->Unit(benchmark::kSecond);

// One kernel value and slope, over a sweep of distances.
template <class K>
void BM_kernel(benchmark::State& st) {
  const K w(3.0);
  double r = 0.0, sum = 0.0;
  for (auto _ : st) {
    r = r < 2.9 ? r + 0.001 : 0.0;
    sum += w.value(r) + w.minus_derivative_over_r(r);
    benchmark::DoNotOptimize(sum);
  }
  st.counters["evaluations/s"] = benchmark::Counter(double(st.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_kernel<sph::Lucy<2>>);
BENCHMARK(BM_kernel<sph::CubicSpline<2>>);
BENCHMARK(BM_kernel<sph::WendlandC2<2>>);

}  // namespace

// One OpenMP thread unless OMP_NUM_THREADS asks for more: the counters are rates of one core
// (README.md), and OpenMP's default, every core, would double some and not others.
int main(int argc, char** argv) {
  if (!std::getenv("OMP_NUM_THREADS")) omp_set_num_threads(1);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
