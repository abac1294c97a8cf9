// md/ potentials and spam/ kernels: published values, normalisation, and forces equal to minus
// the finite-difference gradient of the energy (HOOMD-blue's test_potential habit), with the
// Laplacians (for the configurational temperature, Eq. 5) checked the same way.
#define BOOST_TEST_MODULE potentials
#include <boost/mpl/list.hpp>
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <numbers>
#include <random>

#include "spam/boundaries/walls.hpp"
#include "spam/core/simd.hpp"
#include "spam/core/system.hpp"
#include "spam/md/gravity.hpp"
#include "spam/md/harmonic_bonds.hpp"
#include "spam/md/pair_force.hpp"
#include "spam/md/tether.hpp"
#include "spam/sph/lucy.hpp"

using namespace spam;
using namespace spam::md;
namespace tt = boost::test_tools;

namespace {

template <int D>
struct Dim {
  static constexpr int value = D;
};
using Dims = boost::mpl::list<Dim<1>, Dim<2>, Dim<3>>;

// Central differences of phi(r) (pair level).
template <class P>
void check_pair_derivatives(const P& p, double r) {
  const double h = 1e-5;
  const double e0 = p.evaluate(r * r).energy, ep = p.evaluate((r + h) * (r + h)).energy, em = p.evaluate((r - h) * (r - h)).energy;
  const Pair e = p.evaluate(r * r);
  const double dphi = (ep - em) / (2 * h), d2phi = (ep - 2 * e0 + em) / (h * h);
  // phi': truncation h^2 |phi'''| / 6 with |phi'''| up to ~1e4 for Eq. 27 near r = 0.3 gives
  // ~1e-7; round-off eps |phi| / h ~ 1e-11 |phi|. A wrong formula errs by O(1) relative.
  // phi'': round-off eps |phi| / h^2 ~ 1e-6 |phi| dominates.
  BOOST_TEST(std::abs(e.force_over_r * r + dphi) < 1e-6 * (1.0 + std::abs(dphi) + std::abs(e0)));
  BOOST_TEST(std::abs(e.second_derivative - d2phi) < 1e-5 * (1.0 + std::abs(d2phi) + std::abs(e0)));
}

// Positions on a jittered cubic lattice of spacing a (no two particles closer than a/2).
template <int D>
Columns<D> jittered(std::size_t per_axis, double a, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-0.25 * a, 0.25 * a);
  std::size_t n = 1;
  for (int k = 0; k < D; ++k) n *= per_axis;
  Columns<D> x(D, Eigen::Index(n));
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t rest = i;
    for (int k = 0; k < D; ++k) {
      x(k, Eigen::Index(i)) = a * double(rest % per_axis) + u(rng);
      rest /= per_axis;
    }
  }
  return x;
}

// For a conservative term in a system: dv/dt (m = 1) equals -grad U by central differences, and
// add_laplacian equals the finite-difference Laplacian of U, for every particle.
template <int D>
void check_term(System<D>& s, const Columns<D>& x0) {
  State<D> y(std::size_t(x0.cols()), s.layout());
  y.x() = x0;
  s.bind(y);
  State<D> dydt = y;
  s.rates(0.0, y, dydt);
  Columns<D> F;
  std::vector<double> lap;
  s.configurational(0.0, y, F, lap);
  const double u0 = s.potential_energy(0.0, y);
  const double h1 = 1e-6, h2 = 1e-4;
  double worst_f = 0.0, worst_l = 0.0, scale_f = 0.0, scale_l = 0.0;
  for (Eigen::Index i = 0; i < x0.cols(); ++i) {
    double fd_lap = 0.0;
    for (int a = 0; a < D; ++a) {
      const auto energy_at = [&](double shift) {
        State<D> z = y;
        z.x()(a, i) += shift;
        return s.potential_energy(0.0, z);
      };
      const double fd_force = -(energy_at(h1) - energy_at(-h1)) / (2 * h1);
      fd_lap += (energy_at(h2) - 2 * u0 + energy_at(-h2)) / (h2 * h2);
      worst_f = std::max(worst_f, std::abs(dydt.v()(a, i) - fd_force));
      BOOST_REQUIRE(F(a, i) == dydt.v()(a, i));  // no other terms: F = m dv/dt
      scale_f = std::max(scale_f, std::abs(fd_force));
    }
    worst_l = std::max(worst_l, std::abs(lap[std::size_t(i)] - fd_lap));
    scale_l = std::max(scale_l, std::abs(fd_lap));
  }
  BOOST_TEST_MESSAGE("D = " << D << ": force error " << worst_f << " of " << scale_f << ", laplacian error " << worst_l << " of " << scale_l);
  BOOST_TEST(scale_f > 0.01);  // the configuration exercises the forces
  // Round-off of the energy sums (~1e-14 |U|) over h: ~1e-7 for forces and ~1e-5 for Laplacians.
  BOOST_TEST(worst_f < 1e-6 * (1.0 + scale_f));
  BOOST_TEST(worst_l < 1e-4 * (1.0 + scale_l));
}

template <int D>
Box<D> open_box() {
  Box<D> b;
  b.lo = Vec<D>::Constant(-1.0);
  b.hi = Vec<D>::Constant(10.0);
  return b;
}

template <int D>
Particles particles(std::size_t n) {
  Particles p;
  p.group_names = {"all"};
  for (std::size_t i = 0; i < n; ++i) {
    p.id.push_back(std::int64_t(i));
    p.group.push_back(0);
  }
  return p;
}

}  // namespace

// Eq. 27's published properties: phi(0) = 224, phi(1) = -1 (the minimum), phi and phi' vanish at
// sqrt 2.
BOOST_AUTO_TEST_CASE(hoover_polynomial_values) {
  const HooverPolynomial p;
  BOOST_TEST(p.evaluate(0.0).energy == 224.0);
  BOOST_TEST(p.evaluate(1.0).energy == -1.0);
  BOOST_TEST(p.evaluate(1.0).force_over_r == 0.0);        // stationary at r = 1
  BOOST_TEST(p.evaluate(1.0).second_derivative > 0.0);    // a minimum
  const double r2 = 2.0 * (1.0 - 1e-12);                  // just inside sqrt 2
  BOOST_TEST(std::abs(p.evaluate(r2).energy) < 1e-40);
  BOOST_TEST(std::abs(p.evaluate(r2).force_over_r) < 1e-30);
  BOOST_TEST(p.evaluate(2.0).energy == 0.0);
  for (const double r : {0.3, 0.7, 1.0, 1.2, 1.4}) check_pair_derivatives(p, r);
}

BOOST_AUTO_TEST_CASE(lennard_jones_is_truncated_and_shifted) {
  const LennardJones lj(1.0, 1.0, 2.5);
  BOOST_TEST(lj.evaluate(6.25).energy == 0.0);
  BOOST_TEST(std::abs(lj.evaluate(6.25 * (1 - 1e-12)).energy) < 1e-12);
  // Minimum at 2^(1/6) sigma with depth -eps (minus the shift).
  const double rmin = std::pow(2.0, 1.0 / 6.0);
  BOOST_TEST(std::abs(lj.evaluate(rmin * rmin).force_over_r) < 1e-12);
  BOOST_TEST(lj.evaluate(rmin * rmin).energy == -1.0 - lj.shift, tt::tolerance(1e-14));
  for (const double r : {0.95, 1.1, 1.5, 2.0, 2.4}) check_pair_derivatives(lj, r);
}

// Eq. 45's core: phi(0) = A sigma^8, zero with its slope at sigma, and phi' = -dphi/dr.
BOOST_AUTO_TEST_CASE(core_potential_values) {
  const CorePotential p{1.0, 0.6};
  BOOST_TEST(p.evaluate(0.0).energy == std::pow(0.36, 4), tt::tolerance(1e-15));
  BOOST_TEST(p.evaluate(0.36).energy == 0.0);
  BOOST_TEST(p.evaluate(0.36).force_over_r == 0.0);
  for (const double r : {0.1, 0.3, 0.5, 0.59}) check_pair_derivatives(p, r);
}

// Eqs. 19 and 38: the Lucy weight integrates to one in D dimensions (Simpson's rule, 2000 panels,
// error ~1e-13); it vanishes with its first two derivatives at h.
BOOST_AUTO_TEST_CASE_TEMPLATE(lucy_is_normalised, T, Dims) {
  constexpr int D = T::value;
  const double h = 3.0;
  const sph::Lucy<D> w(h);
  const auto shell = [](double r) { return D == 1 ? 2.0 : D == 2 ? 2.0 * std::numbers::pi * r : 4.0 * std::numbers::pi * r * r; };
  const int n = 2000;
  double sum = 0.0;
  for (int k = 0; k <= n; ++k) {
    const double r = h * k / n;
    sum += (k == 0 || k == n ? 1 : k % 2 ? 4 : 2) * w.value(r) * shell(r);
  }
  BOOST_TEST(sum * h / n / 3.0 == 1.0, tt::tolerance(1e-10));
  BOOST_TEST(w.value(h) == 0.0);
  BOOST_TEST(std::abs(w.derivative(h * (1 - 1e-9))) < 1e-15);
  BOOST_TEST(std::abs(w.second_derivative(h)) == 0.0);
  BOOST_TEST(std::abs(w.second_derivative(h * (1 - 1e-9))) < 1e-8);
  check_pair_derivatives(LucyPotential<D>(h), 0.5);
  check_pair_derivatives(LucyPotential<D>(h), 2.0);
}

// Every conservative term: force = -grad U and Laplacian = div grad U, by finite differences, on
// a jittered lattice in 1, 2 and 3 D.
BOOST_AUTO_TEST_CASE_TEMPLATE(pair_forces_are_minus_the_energy_gradient, T, Dims) {
  constexpr int D = T::value;
  const std::size_t side = D == 1 ? 12 : D == 2 ? 6 : 4;
  const Columns<D> x = jittered<D>(side, 1.0, 3);
  {
    System<D> s(open_box<D>(), particles<D>(std::size_t(x.cols())), 1.0, 0.3);
    s.add(std::make_unique<PairForce<D, HooverPolynomial>>("hoover", HooverPolynomial{}));
    check_term<D>(s, x);
  }
  {
    System<D> s(open_box<D>(), particles<D>(std::size_t(x.cols())), 1.0, 0.3);
    s.add(std::make_unique<PairForce<D, LucyPotential<D>>>("lucy", LucyPotential<D>(1.7)));
    check_term<D>(s, x);
  }
  {
    System<D> s(open_box<D>(), particles<D>(std::size_t(x.cols())), 1.0, 0.3);
    s.add(std::make_unique<PairForce<D, LennardJones>>("lj", LennardJones(1.0, 0.8, 2.0)));
    check_term<D>(s, x);
  }
}

// The force loop's vector path (four partners a time, simd.hpp; taken on processors with AVX2)
// and its plain path give the same accelerations: the same arithmetic per pair, the row sums in
// another order (and fused multiply-adds). On a periodic jittered lattice whose rows are long
// (LJ in 3D, ~20 listed partners) and short (Eq. 27 in 2D, ~4), with partners across the
// periodic faces. Round-off of a sum of n terms of size |f r| is ~n eps max|f r|: 1e-12 of the
// largest acceleration is ample for n < 100; a lost or doubled partner errs by its whole pair
// force (LJ's is 0.04 even at the cutoff).
template <int D, class P>
void check_vector_path(const P& potential, double spacing, std::size_t side) {
  Box<D> box;
  box.lo = Vec<D>::Constant(-0.5 * spacing);
  box.hi = box.lo + Vec<D>::Constant(double(side) * spacing);
  box.periodic.fill(true);
  const Columns<D> x = jittered<D>(side, spacing, 5);
  System<D> s(box, particles<D>(std::size_t(x.cols())), 1.0, 0.3);
  s.add(std::make_unique<PairForce<D, P>>("pair", potential));
  State<D> y(std::size_t(x.cols()), s.layout());
  y.x() = x;
  s.bind(y);
  State<D> plain = y, vector = y;
  simd::avx2() = false;
  s.rates(0.0, y, plain);
  simd::avx2() = true;
  s.rates(0.0, y, vector);
  const double scale = plain.v().cwiseAbs().maxCoeff(), worst = (plain.v() - vector.v()).cwiseAbs().maxCoeff();
  BOOST_TEST_MESSAGE("D = " << D << ": vector - plain " << worst << " of " << scale);
  BOOST_TEST(scale > 0.01);  // the configuration exercises the forces
  BOOST_TEST(worst < 1e-12 * scale);
}

// Without AVX2 the vector path cannot run: the case reports itself skipped (a precondition).
BOOST_AUTO_TEST_CASE(vector_and_plain_force_loops_agree,
                     *boost::unit_test::precondition([](boost::unit_test::test_unit_id) {
                       return boost::test_tools::assertion_result(simd::avx2_supported());
                     })) {
  check_vector_path<3>(LennardJones(1.0, 1.0, 2.5), 1.1, 8);
  check_vector_path<2>(HooverPolynomial{}, 1.0, 12);
  check_vector_path<2>(CorePotential{1.0, 0.6}, 0.45, 14);
  check_vector_path<2>(LucyPotential<2>(1.7), 0.5, 12);  // ~25 listed partners a particle: long rows, as in the free expansion
  check_vector_path<1>(LennardJones(1.0, 0.3, 2.5), 0.3, 40);
}

BOOST_AUTO_TEST_CASE_TEMPLATE(one_body_and_bond_forces_are_minus_the_energy_gradient, T, Dims) {
  constexpr int D = T::value;
  const std::size_t side = D == 1 ? 12 : D == 2 ? 5 : 3;
  const Columns<D> x = jittered<D>(side, 1.0, 5);
  const Columns<D> sites = jittered<D>(side, 1.0, 6);
  const std::size_t n = std::size_t(x.cols());
  for (const int power : {2, 4}) {
    System<D> s(open_box<D>(), particles<D>(n), 1.0, 0.3);
    s.add(std::make_unique<Tether<D>>(sites, 1.3, power, GroupSelector{}));
    check_term<D>(s, x);
  }
  {
    System<D> s(open_box<D>(), particles<D>(n), 1.0, 0.3);
    s.add(std::make_unique<HarmonicBonds<D>>(HarmonicBonds<D>::chain(n, false), 1.0, 1.0));
    check_term<D>(s, x);
  }
  {
    System<D> s(open_box<D>(), particles<D>(n), 1.0, 0.3);
    s.add(std::make_unique<boundaries::WallPotential<D>>(0, 2.3, boundaries::Side::lower, 50.0));
    s.add(std::make_unique<boundaries::WallPotential<D>>(D - 1, 1.6, boundaries::Side::upper, 50.0));
    check_term<D>(s, x);
  }
  {
    System<D> s(open_box<D>(), particles<D>(n), 1.0, 0.3);
    s.add(std::make_unique<Gravity<D>>(Vec<D>::Constant(-0.5)));
    check_term<D>(s, x);
  }
}
