// The SPAM equations (spam/sph/fluid.hpp) against independent computations:
// (that with P = rho^2/2, m = 1 and Lucy's kernel it is MD, Eq. 33, is in test_free_expansion_spam)
// - every pair term is antisymmetric: momentum (and, with XSPH, sum dx/dt = sum v, Eq. 35) is
//   conserved to round-off, and the energy equation balances the kinetic energy exactly;
// - barotropic equations of state: the forces are minus the gradient of sum m e(rho_i) (Eq. 43);
// - heat conduction and viscosity: a temperature wave and a shear wave decay at the rates of
//   the continuum equations, D_T k^2 and nu k^2.
#define BOOST_TEST_MODULE spam
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <functional>
#include <numbers>
#include <random>

#include <fmt/format.h>

#include "spam/app/case_loader.hpp"
#include "spam/core/leapfrog.hpp"
#include "spam/materials/eos.hpp"
#include "spam/sph/gradient.hpp"
#include "spam/sph/kernels.hpp"
#include "spam/sph/lucy.hpp"
#include "spam/sph/mirrors.hpp"
#include "spam/sph/pressure.hpp"

using namespace spam;

namespace {

template <int D>
Simulation<D> build(const std::string& text) {
  return app::build_simulation<D>(CaseDocument::parse(text, "test.toml").root());
}

// A 2D square lattice of n x n particles of mass m at spacing a (density m/a^2), with `terms`, in
// a box of side n a with the given periodicity (periodic on both axes by default).
std::string square_case(int n, double a, const std::string& terms, const std::string& periodic = "[true, true]", double m = 1.0) {
  return fmt::format(R"(
[case]
name = "t"
dimension = 2
[particles]
lattice = "square"
columns = {0}
rows = {0}
spacing = {1}
mass = {5}
[box]
periodic = {4}
lo = [0.0, 0.0]
hi = [{2}, {2}]
{3}
[integrator]
type = "rk4"
dt = 0.05
[[stages]]
name = "run"
duration = 1.0
thermo_interval = 1.0
)",
                     n, a, n * a, terms, periodic, m);
}

// The spam term of a stiff Tait liquid at rho0 = 1 (Lucy, h = 3), followed by `more` of its keys.
std::string tait_liquid(const std::string& more = "") {
  return "[[terms]]\ntype = \"spam\"\nh = 3.0\n[terms.eos]\ntype = \"tait\"\nrho0 = 1.0\nc0 = 5.0\n" + more;
}

// Moves the particles off the lattice and gives them random velocities (and energies), the same
// for every simulation built from the same seed.
template <int D>
void scramble(Simulation<D>& s, double dx, double dv, unsigned seed = 3) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (double& x : s.state.data().first(D * s.state.particles())) x += dx * u(rng);
  for (double& v : s.state.data().subspan(D * s.state.particles(), D * s.state.particles())) v = dv * u(rng);
  for (double& e : s.state.extras()) e *= 1.0 + 0.3 * u(rng);
}

// A spam term with every part at once: the ideal gas with the energy equation (started at e = 1),
// viscosity in the given form, conduction, Monaghan's artificial viscosity, XSPH, gravity (0.1,
// -0.2), Wendland's kernel h = 2, followed by `more` of its keys (a continuity density).
std::string every_part(const std::string& form, const std::string& more = "") {
  return fmt::format(R"([[terms]]
type = "spam"
kernel = "wendland_c2"
h = 2.0
{}
[terms.eos]
type = "ideal_gas"
gamma = 2.0
[terms.viscosity]
shear = 0.3
bulk = 0.1
form = "{}"
[terms.conduction]
kappa = 0.7
[terms.artificial_viscosity]
alpha = 1.0
beta = 2.0
[terms.xsph]
epsilon = 0.5
mean = "geometric"
[terms.gravity]
acceleration = [0.1, -0.2]
[[initial]]
type = "field"
name = "energy"
value = 1.0)",
                     more, form);
}

template <int D>
State<D> rates(Simulation<D>& s) {
  State<D> f(s.state.particles(), s.state.layout());
  s.system.rates(0.0, s.state, f);
  return f;
}

}  // namespace

// Every part at once (ideal gas with the energy equation, viscosity in either form, conduction,
// Monaghan's artificial viscosity, XSPH, gravity) on a scrambled configuration: sum m a = N m g, sum dx/dt =
// sum v, and d/dt (K + sum m e - sum m g.x) = sum m v.a + sum m de/dt - sum m g.v = 0, each to
// round-off relative to the sizes of the terms summed.
BOOST_AUTO_TEST_CASE(conservation_to_round_off) {
  for (const std::string form : {"tensor", "pair"}) {
  BOOST_TEST_CONTEXT("viscosity form " << form) {
  const std::string terms = every_part(form);
  Simulation<2> s = build<2>(square_case(12, 0.6, terms));
  scramble(s, 0.2, 0.5);
  const State<2> f = rates(s);
  const double m = s.system.mass();
  const Vec<2> p = m * f.v().rowwise().sum() - double(s.state.particles()) * m * Vec<2>(0.1, -0.2);
  BOOST_TEST(p.norm() < 1e-13 * m * f.v().cwiseAbs().sum());
  const Vec<2> drift = f.x().rowwise().sum() - s.state.v().rowwise().sum();
  BOOST_TEST(drift.norm() < 1e-13 * f.x().cwiseAbs().sum());
  BOOST_TEST((f.x() - s.state.v()).norm() > 0.0);  // XSPH did change dx/dt
  const auto de = f.field(f.field_index("energy"));
  double power = 0.0, size = 0.0;
  for (std::size_t i = 0; i < s.state.particles(); ++i) {
    const double work = m * s.state.v().col(Eigen::Index(i)).dot(f.v().col(Eigen::Index(i)));
    power += work + m * de[i];
    size += std::abs(work) + std::abs(m * de[i]);
  }
  // Gravity's work, sum m v.g, is what the potential -sum m g.x loses.
  const double gravity_work = m * Vec<2>(0.1, -0.2).dot(s.state.v().rowwise().sum());
  BOOST_TEST(std::abs(power - gravity_work) < 1e-13 * size);
  }
  }
}

// The leapfrog with predicted variables (core/leapfrog.hpp) on a dissipative fluid with every
// part that makes it velocity-dependent or gives it extra variables (the ideal gas's energy, the
// continuity density, viscosity in the pair form, conduction, artificial viscosity, XSPH's dx/dt,
// gravity), scrambled: every step's update is linear
// in the rates, so the momentum changes by N m g t to round-off (1e-12 of the momenta summed), and
// the conserved energy K + sum m e - sum m g.x (the ideal gas) drifts by the integrator's error
// alone, O(dt^2): halving dt from 0.004 to 0.002 must cut it 3.5-4.5 fold (second order; a
// first-order slip in the predicted variables would give 2).
BOOST_AUTO_TEST_CASE(the_leapfrog_keeps_momentum_and_converges_in_energy) {
  const std::string terms = every_part("pair", "density = \"continuity\"");
  const auto run = [&](double dt) {
    Simulation<2> s = build<2>(square_case(12, 0.6, terms));
    s.integrator = std::make_unique<Leapfrog<2>>();
    scramble(s, 0.1, 0.3);
    s.system.prepare(s.state);  // the continuity density from the scrambled positions
    const double m = s.system.mass(), T = 0.4;
    const auto energy = [&] { return s.system.kinetic_energy(s.state) + s.system.potential_energy(0.0, s.state); };
    const double e0 = energy();
    const Vec<2> p0 = m * s.state.v().rowwise().sum();
    s.integrator->start(s.system, s.state, 0.0, dt);
    const long n = std::lround(T / dt);
    for (long k = 0; k < n; ++k) {
      if (const auto perm = s.system.begin_step(s.state); !perm.empty()) s.integrator->permute(perm);
      s.integrator->step(s.system, s.state, double(k) * dt, dt);
    }
    const Vec<2> dp = m * s.state.v().rowwise().sum() - p0 - double(s.state.particles()) * m * T * Vec<2>(0.1, -0.2);
    BOOST_TEST(dp.norm() < 1e-12 * m * s.state.v().cwiseAbs().sum());
    return std::abs(energy() - e0);
  };
  const double coarse = run(0.004), fine = run(0.002);
  BOOST_TEST_MESSAGE("leapfrog, dissipative ideal gas: energy error " << coarse << " at dt = 0.004, " << fine << " at 0.002");
  BOOST_TEST(coarse / fine > 3.5);
  BOOST_TEST(coarse / fine < 4.5);
}

// The neighbour skin defaults to a tenth of the kernel range (System::kSkinFraction), so that a
// scene in small units (spacing 0.01, h = 0.03, a periodic box 0.12 wide: an absolute 0.3 would
// need a box of 0.66) builds, and its rates are those of the same scene in units of the spacing
// with lengths scaled by 0.01 and masses by 1e-4 (the same density and pressure, so dv/dt =
// -grad p / rho grows as 1 / length: 0.01 times the small scene's equals the unit scene's), to
// round-off.
BOOST_AUTO_TEST_CASE(the_default_skin_is_in_the_scenes_units) {
  const auto scene = [](double a) {
    return square_case(12, a, fmt::format("[[terms]]\ntype = \"spam\"\nh = {}\n[terms.eos]\ntype = \"tait\"\nrho0 = 1.0\nc0 = 5.0\n", 3 * a),
                       "[true, true]", a * a);
  };
  Simulation<2> small = build<2>(scene(0.01)), unit = build<2>(scene(1.0));
  BOOST_TEST(small.system.neighbours()->skin() == 0.003, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(unit.system.neighbours()->skin() == 0.3, boost::test_tools::tolerance(1e-12));
  // The same relative scramble: positions scaled by 0.01, velocities zero.
  scramble(unit, 0.2, 0.0);
  small.state.x() = 0.01 * unit.state.x();
  const State<2> fs = rates(small), fu = rates(unit);
  const double scale = fu.v().cwiseAbs().maxCoeff();
  BOOST_TEST(scale > 0.0);
  BOOST_TEST((0.01 * fs.v() - fu.v()).cwiseAbs().maxCoeff() < 1e-10 * scale);
}

// A fluid whose stress is its pressure alone takes a pair loop of its own (Fluid::
// pressure_only), and where the processor has AVX2, the density and that loop take partners
// four at a time. Both must give the general loop's rates: the same
// model with Monaghan's artificial viscosity at alpha = beta = 0 (which adds exactly zero, but
// takes the general loop), with the vector paths off (the plain sums, the reference) and on. In
// 2D and 3D, for polytropic gases with summation density (gamma = 2, the paper's, and 1.5 with
// unequal masses, as after rezoning; with Lucy's kernel and with the cubic spline, whose two
// pieces the vector path selects lane by lane), an ideal gas with the energy equation (with
// Lucy's kernel, and in 2D with Wendland's), and a Tait liquid with continuity
// density and gravity, on a scrambled configuration. The plain loops take the same sums in the
// same order (here bit for bit); the vector ones reorder each particle's sum over its 30-odd
// partners (70-odd in 3D), a round-off of some 1e-16 of the largest rate (at most 1.6e-15
// measured). The tolerance, 1e-14 of the largest rate, leaves a factor of 6 over that; a wrong
// sign, a missing factor or a lost partner would be of the order of the rates themselves.
struct PressureOnlyModel {
  std::string term, initial;
  bool masses;  // unequal particle masses
};

// The largest difference between the rates of each model of `models` in the scene scene(terms)
// and those of the same with a zero artificial viscosity on the plain path, for the model as it
// is and with that viscosity, on the plain or the vector path.
template <int D>
void check_pressure_only(const std::function<std::string(const std::string&)>& scene, const std::vector<PressureOnlyModel>& models, bool vector) {
  const std::string none = "[terms.artificial_viscosity]\nalpha = 0.0\nbeta = 0.0\n";
  const bool had_avx2 = simd::avx2();
  for (const PressureOnlyModel& model : models) {
    const auto evaluate = [&](const std::string& text, bool on_vector) {
      Simulation<D> s = build<D>(scene(text));
      scramble(s, 0.2, 0.5);
      if (model.masses) {  // the masses of a rezoned scene, each particle its own
        Particles p = s.system.particles();
        std::vector<std::size_t> same(s.state.particles());
        for (std::size_t i = 0; i < same.size(); ++i) {
          same[i] = i;
          p.mass.push_back(s.system.mass() * (0.5 + double(i % 7) / 6.0));
        }
        s.system.remap(p, same);
      }
      simd::avx2() = on_vector;
      const State<D> f = rates(s);
      simd::avx2() = had_avx2;
      return std::vector<double>(f.data().begin(), f.data().end());
    };
    const std::vector<double> reference = evaluate(model.term + none + model.initial, false);
    double largest = 0.0;
    for (const double r : reference) largest = std::max(largest, std::abs(r));
    BOOST_TEST(largest > 0.1);
    for (const bool general : {false, true}) {
      const std::vector<double> f = evaluate(model.term + (general ? none : "") + model.initial, vector);
      BOOST_REQUIRE(f.size() == reference.size());
      double difference = 0.0;
      for (std::size_t k = 0; k < f.size(); ++k) difference = std::max(difference, std::abs(f[k] - reference[k]));
      BOOST_TEST_MESSAGE("pressure-only loop, " << D << "D: " << (general ? "general" : "pressure-only") << (vector ? ", vector" : ", plain")
                                                 << ": largest difference " << difference << " of rates up to " << largest);
      BOOST_TEST(difference <= 1e-14 * largest);
    }
  }
}

// The pressure-only loop's models in 2D and 3D, on the plain or the vector path.
void check_pressure_only_models(bool vector) {
  const std::string polytrope = "[[terms]]\ntype = \"spam\"\nh = 2.0\n[terms.eos]\ntype = \"polytrope\"\n";
  const std::string spline = "[[terms]]\ntype = \"spam\"\nkernel = \"cubic_spline\"\nh = 2.0\n[terms.eos]\ntype = \"polytrope\"\n";
  const std::string energy = "[[initial]]\ntype = \"field\"\nname = \"energy\"\nvalue = 1.5\n";
  const std::string tait = "[[terms]]\ntype = \"spam\"\nh = 2.0\ndensity = \"continuity\"\n[terms.eos]\ntype = \"tait\"\nrho0 = 2.0\nc0 = 5.0\n"
                           "[terms.gravity]\nacceleration = ";
  check_pressure_only<2>([](const std::string& terms) { return square_case(12, 0.7, terms); },
                         {
                             {polytrope, "", false},  // P / rho^2 = K: the rates do not depend on the density
                             {polytrope + "gamma = 1.5\n", "", true},
                             {spline + "gamma = 1.5\n", "", true},
                             {"[[terms]]\ntype = \"spam\"\nh = 2.0\n[terms.eos]\ntype = \"ideal_gas\"\ngamma = 1.4\n", energy, false},
                             {"[[terms]]\ntype = \"spam\"\nkernel = \"wendland_c2\"\nh = 2.0\n[terms.eos]\ntype = \"ideal_gas\"\ngamma = 1.4\n", energy,
                              false},
                             {tait + "[0.0, -0.3]\n", "", true},
                         },
                         vector);
  // In 3D, 500 particles on an fcc lattice at density 1 in a periodic cube of side 7.9.
  check_pressure_only<3>(
      [](const std::string& terms) {
        return "[case]\nname = \"t\"\ndimension = 3\n[particles]\nlattice = \"fcc\"\ncells = [5, 5, 5]\ndensity = 1.0\n[box]\n"
               "periodic = [true, true, true]\n" +
               terms + "[integrator]\ntype = \"rk4\"\ndt = 0.05\n[[stages]]\nname = \"run\"\nduration = 1.0\nthermo_interval = 1.0\n";
      },
      {
          {polytrope + "gamma = 1.5\n", "", true},
          {spline + "gamma = 1.5\n", "", true},
          {"[[terms]]\ntype = \"spam\"\nh = 2.0\n[terms.eos]\ntype = \"ideal_gas\"\ngamma = 1.4\n", energy, false},
          {tait + "[0.0, 0.0, -0.3]\n", "", false},
      },
      vector);
}

BOOST_AUTO_TEST_CASE(the_pressure_only_loop_gives_the_general_loops_rates) { check_pressure_only_models(false); }

// Without AVX2 the vector path cannot run: the case reports itself skipped (a precondition).
BOOST_AUTO_TEST_CASE(the_pressure_only_loop_gives_the_general_loops_rates_on_the_vector_path,
                     *boost::unit_test::precondition([](boost::unit_test::test_unit_id) {
                       return boost::test_tools::assertion_result(simd::avx2_supported());
                     })) {
  check_pressure_only_models(true);
}

// The general loop's real pairs on the vector path for a liquid (liquid.hpp) against the plain
// path: a Tait liquid with its continuity density scrambled by +-30% and random velocities, so
// that delta-SPH's diffusion (with the hydrostatic correction under gravity) and Monaghan's
// artificial viscosity (alpha 0.5, beta 1, on the approaching half of the pairs) act on every
// particle; in 2D with mirrors at the floor and the left wall and their corner (the images stay
// on the plain path), with Lucy's, the cubic spline and Wendland's kernels, and in a tank of
// wall particles (boundary.hpp; their velocities random too, so that the no-slip velocity the
// viscosity reads differs from the one the continuity reads, and the diffusion is left out of
// their pairs); in 3D periodic. Each scene again with the pair form of viscosity (shear and bulk,
// so that its radial part acts), XSPH (geometric or arithmetic mean) and shifting at each
// particle's own speed (so that the partners' scales differ). The vector path reorders each particle's sum over its partners:
// round-off of some 1e-16 of the largest rate, against the tolerance 1e-14 of the pressure-only
// check above; a wrong sign, a lost partner or a term left out would be of the order of the
// rates (the walls' viscosity reading their own velocity: 1.96 of rates up to 7.9).
template <int D>
void check_liquid_rows(const std::string& text) {
  const bool had_avx2 = simd::avx2();
  const auto evaluate = [&](bool on_vector) {
    Simulation<D> s = build<D>(text);
    scramble(s, 0.2, 0.5);
    simd::avx2() = on_vector;
    const State<D> f = rates(s);
    simd::avx2() = had_avx2;
    return std::vector<double>(f.data().begin(), f.data().end());
  };
  const std::vector<double> plain = evaluate(false), vector = evaluate(true);
  BOOST_REQUIRE(plain.size() == vector.size());
  double largest = 0.0, difference = 0.0;
  for (std::size_t k = 0; k < plain.size(); ++k) {
    largest = std::max(largest, std::abs(plain[k]));
    difference = std::max(difference, std::abs(vector[k] - plain[k]));
  }
  BOOST_TEST_MESSAGE("liquid rows, " << D << "D: largest difference " << difference << " of rates up to " << largest);
  BOOST_TEST(largest > 0.1);
  BOOST_TEST(difference <= 1e-14 * largest);
}

BOOST_AUTO_TEST_CASE(the_liquids_vector_path_gives_the_general_loops_rates,
                     *boost::unit_test::precondition([](boost::unit_test::test_unit_id) {
                       return boost::test_tools::assertion_result(simd::avx2_supported());
                     })) {
  const auto liquid = [](const std::string& kernel, const std::string& gravity, const std::string& walls) {
    return "[[terms]]\ntype = \"spam\"\nkernel = \"" + kernel + "\"\nh = 2.0\ndensity = \"continuity\"\n[terms.eos]\ntype = \"tait\"\n"
           "rho0 = 2.0\nc0 = 5.0\n[terms.artificial_viscosity]\nalpha = 0.5\nbeta = 1.0\n[terms.density_diffusion]\ndelta = 0.1\n"
           "[terms.gravity]\nacceleration = " + gravity + "\n" + walls;
  };
  const std::string walls = "[[terms.mirrors]]\nnormal = [0.0, 1.0]\noffset = 0.0\n[[terms.mirrors]]\nnormal = [1.0, 0.0]\noffset = 0.0\n";
  const std::string viscous = "[terms.viscosity]\nshear = 0.3\nbulk = 0.1\nform = \"pair\"\n[terms.shifting]\nspacing = 0.7\nspeed = \"own\"\n";
  const std::string geometric = viscous + "[terms.xsph]\nepsilon = 0.5\nmean = \"geometric\"\n";
  const std::string arithmetic = viscous + "[terms.xsph]\nepsilon = 0.5\nmean = \"arithmetic\"\n";
  for (const std::string kernel : {"lucy", "cubic_spline", "wendland_c2"})
    for (const std::string& more : {std::string(), geometric})
      check_liquid_rows<2>(square_case(12, 0.7, liquid(kernel, "[0.0, -0.3]", walls + more), "[false, false]"));
  // A liquid 8 x 6 in a tank of wall particles two layers deep (h = 2), open at the top.
  for (const std::string& more : {std::string(), arithmetic})
    check_liquid_rows<2>("[case]\nname = \"t\"\ndimension = 2\n"
                         "[[particles]]\ngroup = \"walls\"\nspacing = 1.0\ndensity = 2.0\norigin = [0.0, 0.0]\n"
                         "region = { type = \"difference\", regions = [{ type = \"box\", lo = [-2.0, -2.0], hi = [10.0, 9.0] }, "
                         "{ type = \"box\", lo = [0.0, 0.0], hi = [8.0, 9.0] }] }\n"
                         "[[particles]]\ngroup = \"liquid\"\nspacing = 1.0\ndensity = 2.0\norigin = [0.0, 0.0]\n"
                         "region = { type = \"box\", lo = [0.0, 0.0], hi = [8.0, 6.0] }\n"
                         "[box]\nperiodic = [false, false]\nlo = [-2.0, -2.0]\nhi = [10.0, 9.0]\n" +
                         liquid("wendland_c2", "[0.0, -0.3]", "[terms.boundary_particles]\ngroups = \"walls\"\n" + more) +
                         "[[terms]]\ntype = \"fixed\"\ngroups = \"walls\"\n"
                         "[integrator]\ntype = \"leapfrog\"\ndt = 0.05\n[[stages]]\nname = \"run\"\nduration = 1.0\nthermo_interval = 1.0\n");
  for (const std::string& more : {std::string(), geometric})
    check_liquid_rows<3>("[case]\nname = \"t\"\ndimension = 3\n[particles]\nlattice = \"fcc\"\ncells = [5, 5, 5]\ndensity = 1.0\n[box]\n"
                         "periodic = [true, true, true]\n" + liquid("wendland_c2", "[0.0, 0.0, -0.3]", more) +
                         "[integrator]\ntype = \"rk4\"\ndt = 0.05\n[[stages]]\nname = \"run\"\nduration = 1.0\nthermo_interval = 1.0\n");
}

// Two liquids in one periodic box of side 10 (phases.hpp): a heavy set (rest density 2, mass 2)
// beside a light one (rest density 1, mass 1), on one square lattice of spacing 1; Tait's
// equations with the same B = rho0 c0^2 / gamma = 100 / 7 (the heavy c0 = 10 / sqrt(2)), so that
// the two have the same pressure where rho / rho0 is the same. Wendland's C2, h = 2.5; `more`
// adds keys to the spam term.
std::string two_liquids(const std::string& more = "") {
  return R"(
[case]
name = "t"
dimension = 2
[[particles]]
group = "heavy"
spacing = 1.0
density = 2.0
region = { type = "box", lo = [0.0, 0.0], hi = [5.0, 10.0] }
[[particles]]
group = "light"
spacing = 1.0
density = 1.0
region = { type = "box", lo = [5.0, 0.0], hi = [10.0, 10.0] }
[box]
periodic = [true, true]
lo = [0.0, 0.0]
hi = [10.0, 10.0]
[[terms]]
type = "spam"
kernel = "wendland_c2"
h = 2.5
density = "continuity"
[terms.eos]
type = "tait"
rho0 = 1.0
c0 = 10.0
[[terms.materials]]
groups = "heavy"
eos = { type = "tait", rho0 = 2.0, c0 = 7.0710678118654755 }
)" + more + R"(
[integrator]
type = "leapfrog"
dt = 0.01
[[stages]]
name = "run"
duration = 0.1
thermo_interval = 0.1
)";
}

// The two liquids' pair sums written out over all pairs (minimum image): Colagrossi & Landrini's
// motion and continuity, and delta-SPH's diffusion between particles of one material only, with
// `one_material` the forms of a single liquid instead (-m_j (p_i / rho_i^2 + p_j / rho_j^2) and
// m_j v_ij), for comparison. Returns dv/dt (D x N) and drho/dt.
std::pair<Columns<2>, std::vector<double>> two_liquid_sums(const Simulation<2>& s, double delta, bool one_material = false) {
  const sph::WendlandC2<2> w(2.5);
  const auto& P = s.system.particles();
  const std::size_t n = s.state.particles(), heavy = P.group_index("heavy");
  const auto x = s.state.x(), v = s.state.v();
  const auto rho = s.state.field(s.state.field_index("density"));
  const double B = 100.0 / 7.0;
  const auto rho0 = [&](std::size_t i) { return P.group[i] == heavy ? 2.0 : 1.0; };
  const auto p = [&](std::size_t i) { return B * (std::pow(rho[i] / rho0(i), 7.0) - 1.0); };
  Columns<2> a = Columns<2>::Zero(2, Eigen::Index(n));
  std::vector<double> drho(n, 0.0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      Vec<2> r = x.col(Eigen::Index(i)) - x.col(Eigen::Index(j));
      for (int d = 0; d < 2; ++d) r[d] -= 10.0 * std::round(r[d] / 10.0);
      if (r.norm() >= 2.5) continue;
      const double F = w.minus_derivative_over_r(r.norm()), mi = P.mass[i], mj = P.mass[j];
      const Vec<2> g = -F * r;  // grad_i w_ij
      const Vec<2> vij = v.col(Eigen::Index(i)) - v.col(Eigen::Index(j));
      const double A = one_material ? p(i) / (rho[i] * rho[i]) + p(j) / (rho[j] * rho[j]) : (p(i) + p(j)) / (rho[i] * rho[j]);
      a.col(Eigen::Index(i)) -= mj * A * g;
      a.col(Eigen::Index(j)) += mi * A * g;
      drho[i] += (one_material ? mj : rho[i] * mj / rho[j]) * vij.dot(g);
      drho[j] += (one_material ? mi : rho[j] * mi / rho[i]) * vij.dot(g);
      if (P.group[i] == P.group[j]) {
        const double c0 = P.group[i] == heavy ? 7.0710678118654755 : 10.0;
        const double psi = 2.0 * delta * 0.5 * 2.5 * c0 * (rho[j] - rho[i]) * F;
        drho[i] += mj / rho[j] * psi;
        drho[j] -= mi / rho[i] * psi;
      }
    }
  return {a, drho};
}

// The term's rates for two liquids against the sums written out, on a scrambled configuration
// (positions moved by up to 0.2, velocities up to 0.5, densities 30% either way), with density
// diffusion: to 1e-12 of the largest rate (round-off: the loop and the written-out sums add the
// same terms in different orders; measured 6e-16 and 3e-16). The single liquid's forms differ
// from them by far more (measured: 0.63 and 0.18 of the largest rate), so the check tells the
// two apart.
BOOST_AUTO_TEST_CASE(two_liquids_take_colagrossi_and_landrinis_pair_terms) {
  Simulation<2> s = build<2>(two_liquids("[terms.density_diffusion]\ndelta = 0.1\n"));
  scramble(s, 0.2, 0.5);
  const State<2> f = rates(s);
  const auto [a, drho] = two_liquid_sums(s, 0.1);
  const auto df = f.field(f.field_index("density"));
  double largest_a = 0.0, largest_rho = 0.0, diff_a = 0.0, diff_rho = 0.0;
  for (std::size_t i = 0; i < drho.size(); ++i) {
    largest_a = std::max(largest_a, a.col(Eigen::Index(i)).norm());
    largest_rho = std::max(largest_rho, std::abs(drho[i]));
    diff_a = std::max(diff_a, (a.col(Eigen::Index(i)) - f.v().col(Eigen::Index(i))).norm());
    diff_rho = std::max(diff_rho, std::abs(drho[i] - df[i]));
  }
  const auto [a1, drho1] = two_liquid_sums(s, 0.1, true);
  double one_a = 0.0, one_rho = 0.0;
  for (std::size_t i = 0; i < drho.size(); ++i) {
    one_a = std::max(one_a, (a1.col(Eigen::Index(i)) - a.col(Eigen::Index(i))).norm());
    one_rho = std::max(one_rho, std::abs(drho1[i] - drho[i]));
  }
  BOOST_TEST_MESSAGE(fmt::format("two liquids: rates against the sums written out {:.1e} (dv/dt) and {:.1e} (drho/dt) of the largest; "
                                 "the one-liquid forms differ by {:.2f} and {:.2f}", diff_a / largest_a, diff_rho / largest_rho,
                                 one_a / largest_a, one_rho / largest_rho));
  BOOST_TEST(diff_a <= 1e-12 * largest_a);
  BOOST_TEST(diff_rho <= 1e-12 * largest_rho);
  BOOST_TEST(one_a > 0.01 * largest_a);
  BOOST_TEST(one_rho > 0.01 * largest_rho);
  // Momentum, pair by pair.
  Vec<2> momentum = Vec<2>::Zero();
  double size = 0.0;
  for (std::size_t i = 0; i < drho.size(); ++i) {
    momentum += s.system.particles().mass[i] * f.v().col(Eigen::Index(i));
    size += s.system.particles().mass[i] * f.v().col(Eigen::Index(i)).norm();
  }
  BOOST_TEST(momentum.norm() < 1e-13 * size);
}

// The same two liquids on the liquid's vector path (liquid.hpp) against the plain path, as for
// one liquid above: with Monaghan's artificial viscosity, delta-SPH within each material and
// gravity, scrambled; the same 1e-14 of the largest rate.
BOOST_AUTO_TEST_CASE(two_liquids_take_the_same_pair_terms_on_the_vector_path,
                     *boost::unit_test::precondition([](boost::unit_test::test_unit_id) {
                       return boost::test_tools::assertion_result(simd::avx2_supported());
                     })) {
  check_liquid_rows<2>(two_liquids("[terms.artificial_viscosity]\nalpha = 0.5\nbeta = 1.0\n[terms.density_diffusion]\ndelta = 0.1\n"
                                   "[terms.gravity]\nacceleration = [0.0, -0.3]\n"));
}

// The energy K + sum_i m_i e_i(rho_i) of two liquids without dissipation is constant in time:
// sum_i m_i v_i . a_i + sum_i m_i (p_i / rho_i^2) drho_i/dt = 0 pair by pair (phases.hpp), to
// round-off against the sizes of the terms summed, on the scrambled configuration. A motion and a
// continuity of different forms (the one-liquid continuity beside the two liquids' motion) leave
// a power of a hundredth of those sizes (measured), which the check's 1e-3 catches.
BOOST_AUTO_TEST_CASE(two_liquids_keep_their_energy) {
  Simulation<2> s = build<2>(two_liquids());
  scramble(s, 0.2, 0.5);
  const State<2> f = rates(s);
  const auto rho = s.state.field(s.state.field_index("density"));
  const auto df = f.field(f.field_index("density"));
  const auto [a1, drho1] = two_liquid_sums(s, 0.0, true);
  const auto& P = s.system.particles();
  const std::size_t heavy = P.group_index("heavy");
  double power = 0.0, mixed = 0.0, size = 0.0;
  for (std::size_t i = 0; i < rho.size(); ++i) {
    const double rho0 = P.group[i] == heavy ? 2.0 : 1.0, p = 100.0 / 7.0 * (std::pow(rho[i] / rho0, 7.0) - 1.0);
    const double work = P.mass[i] * s.state.v().col(Eigen::Index(i)).dot(f.v().col(Eigen::Index(i)));
    const double compression = P.mass[i] * p / (rho[i] * rho[i]);
    power += work + compression * df[i];
    mixed += work + compression * drho1[i];
    size += std::abs(work) + std::abs(compression * df[i]);
  }
  BOOST_TEST_MESSAGE(fmt::format("two liquids: power {:.1e} of the terms' sizes; with the one-liquid continuity {:.1e}", power / size, mixed / size));
  BOOST_TEST(std::abs(power) < 1e-13 * size);
  BOOST_TEST(std::abs(mixed) > 1e-3 * size);
}

// At one pressure on the unscrambled lattice the two liquids are in equilibrium: their densities
// 2 and 1 times (1 + p0 / B)^(1/7), p0 = 0.5, give every particle the same volume, so the volume
// sums of the pair terms cancel by the lattice's symmetry and nothing moves, to round-off
// (1e-12 of p0 / (rho h); measured 1e-16). The single liquid's forms push the interface rows
// with p0 / rho_i^2 sum_j m_j grad w (measured: 0.11, more than half of p0 / (rho h)), more than
// twice the gravity of cases/two-layer-tank.
BOOST_AUTO_TEST_CASE(two_liquids_at_one_pressure_stay_at_rest) {
  const double B = 100.0 / 7.0, p0 = 0.5, expand = std::pow(1.0 + p0 / B, 1.0 / 7.0);
  Simulation<2> s = build<2>(two_liquids(fmt::format("[[initial]]\ntype = \"field\"\nname = \"density\"\ngroups = \"heavy\"\nvalue = {}\n"
                                                     "[[initial]]\ntype = \"field\"\nname = \"density\"\ngroups = \"light\"\nvalue = {}\n",
                                                     2.0 * expand, expand)));
  const State<2> f = rates(s);
  const auto [a1, drho1] = two_liquid_sums(s, 0.0, true);
  double largest = 0.0, spurious = 0.0;
  for (std::size_t i = 0; i < s.state.particles(); ++i) {
    largest = std::max(largest, f.v().col(Eigen::Index(i)).norm());
    spurious = std::max(spurious, a1.col(Eigen::Index(i)).norm());
  }
  const double scale = p0 / (1.0 * 2.5);
  BOOST_TEST_MESSAGE(fmt::format("two liquids at one pressure: largest acceleration {:.1e}, the one-liquid forms' {:.3f} (p0 / (rho h) = {})",
                                 largest, spurious, scale));
  BOOST_TEST(largest < 1e-12 * scale);
  BOOST_TEST(spurious > 0.05 * scale);
}

// Barotropic equations of state with summation density are Hamiltonian: the acceleration is
// -grad (sum_i m e(rho_i) + Phi_surface) / m, checked as a directional derivative along a random direction
// by central differences (step 1e-6: error ~1e-12 relative, well inside 1e-7).
BOOST_AUTO_TEST_CASE(barotropic_forces_are_energy_gradients) {
  for (const std::string eos : {"type = \"polytrope\"\nK = 0.5\ngamma = 2.0", "type = \"polynomial\"\nrho0 = 1.0",
                                "type = \"tait\"\nrho0 = 1.0\nc0 = 3.0\ngamma = 7.0"}) {
    for (const std::string kernel : {"lucy", "cubic_spline", "wendland_c2"}) {
      // With the surface energy of Eq. 44 (c = 1/10), which must be a potential as well.
      const std::string terms = fmt::format(
          "[[terms]]\ntype = \"surface_energy\"\nkernel = \"{0}\"\nh = 2.5\n[[terms]]\ntype = \"spam\"\nkernel = \"{0}\"\nh = 2.5\n[terms.eos]\n{1}",
          kernel, eos);
      Simulation<2> s = build<2>(square_case(10, 1.0, terms));
      scramble(s, 0.25, 0.0);
      const State<2> f = rates(s);
      std::mt19937_64 rng(11);
      std::normal_distribution<double> g;
      Columns<2> dir(2, Eigen::Index(s.state.particles()));
      for (Eigen::Index k = 0; k < dir.size(); ++k) dir.data()[k] = g(rng);
      const double eps = 1e-6;
      State<2> plus = s.state, minus = s.state;
      plus.x() += eps * dir;
      minus.x() -= eps * dir;
      const double dphi = (s.system.potential_energy(0, plus) - s.system.potential_energy(0, minus)) / (2 * eps);
      const double work = -s.system.mass() * (f.v().array() * dir.array()).sum();
      BOOST_TEST_CONTEXT(kernel << ", " << eos) {
        BOOST_TEST(dphi == work, boost::test_tools::tolerance(1e-7));
        BOOST_TEST(f.v().rowwise().sum().norm() < 1e-13 * f.v().cwiseAbs().sum());  // momentum
      }
    }
  }
}

// Conduction alone: particles held fixed on a periodic 1D lattice (spacing 1, m = 1), ideal gas
// gamma = 3, e = e0 + A sin(k x). The continuum energy equation is then dT/dt = (gamma - 1)
// kappa / rho d2T/dx2: the wave decays at (gamma - 1) kappa k^2. SPAM's pair form of the heat
// term, de_i/dt = sum_j 2 kappa m (T_i - T_j) w'(r_ij) / r_ij / (rho_i rho_j), gives on the lattice
// the rate (gamma - 1) 2 kappa L(k) / rho^2 with L(k) = 2 sum_{s > 0} (1 - cos k s) (-w'(s) / s)
// (-> rho k^2 / 2 as k h -> 0) and rho = sum_s w(s) the lattice density. Checked to 0.5% (the
// amplitude is small, RK4's error negligible); the continuum rate is approached as k h -> 0.
BOOST_AUTO_TEST_CASE(temperature_wave_decays_at_the_fourier_rate) {
  const int n = 200;
  const double wavelength = 50.0, kappa = 0.5, gamma = 3.0;
  Simulation<1> s = build<1>(fmt::format(R"(
[case]
name = "t"
dimension = 1
[particles]
lattice = "chain"
count = {0}
[box]
periodic = [true]
lo = [0.5]
hi = [{1}]
[[terms]]
type = "spam"
h = 3.0
[terms.eos]
type = "ideal_gas"
gamma = {2}
[terms.conduction]
kappa = {3}
[[terms]]
type = "fixed"
groups = ["all"]
[[initial]]
type = "field"
name = "energy"
value = 1.0
[integrator]
type = "rk4"
dt = 0.1
[[stages]]
name = "run"
duration = 1.0
thermo_interval = 1.0
)",
                                         n, n + 0.5, gamma, kappa));
  const double k = 2 * std::numbers::pi / wavelength;
  auto e = s.state.field(s.state.field_index("energy"));
  for (std::size_t i = 0; i < e.size(); ++i) e[i] = 1.0 + 0.01 * std::sin(k * s.state.x()(0, Eigen::Index(i)));
  const auto amplitude = [&] {
    double a = 0.0;
    for (std::size_t i = 0; i < e.size(); ++i) a += 2.0 / n * (e[i] - 1.0) * std::sin(k * s.state.x()(0, Eigen::Index(i)));
    return a;
  };
  const double a0 = amplitude(), t = 40.0, dt = 0.1;
  for (int step = 0; step < int(t / dt); ++step) s.integrator->step(s.system, s.state, step * dt, dt);
  const double rate = -std::log(amplitude() / a0) / t, continuum = (gamma - 1) * kappa * k * k;
  const sph::Lucy<1> w(3.0);
  double L = 0.0, rho = w.value(0.0);
  for (int j = 1; j < 3; ++j) L += 2.0 * (1.0 - std::cos(k * j)) * w.minus_derivative_over_r(j), rho += 2.0 * w.value(j);
  const double lattice = (gamma - 1) * 2.0 * kappa * L / (rho * rho);
  BOOST_TEST_MESSAGE("temperature wave: rate " << rate << ", lattice SPAM " << lattice << ", continuum " << continuum);
  BOOST_TEST(rate == lattice, boost::test_tools::tolerance(0.005));
  BOOST_TEST(rate == continuum, boost::test_tools::tolerance(0.03));  // measured 2.2% low at k h = 0.38
}

// Viscosity: a shear wave v_x = A sin(k y) in a periodic 2D fluid at rest (stiff Tait liquid,
// rho = 1) decays as exp(-nu k^2 t), nu = eta / rho, with no density change to first order. On
// the square lattice the tensor form (viscosity.hpp) gives it exactly: the gradient at i is
// dv_x/dy = A g cos(k y_i), g = (m / rho) sum_s F(|s|) s_y sin(k s_y) (F = -w'(r) / r, s the
// lattice vectors), the stress eta times that, and its SPAM divergence -(eta / rho) g^2 A
// sin(k y_i): the lattice rate eta g^2 / rho, with rho = sum_s m w(|s|) the summation density.
// Checked to 0.1% (measured: the same to the 5 digits printed; A = 1e-3: the density change and
// the rows' slide are second order; RK4's error at dt = 0.05 is ~1e-9 of the rate). g -> k as
// k h -> 0: the continuum rate eta k^2 / rho is approached, 3.9% above the lattice's at
// wavelength 30 with h = 3 (k h = 0.63; the smoothed derivative's (k h)^2 <q^2> lowers it).
BOOST_AUTO_TEST_CASE(shear_wave_decays_at_the_viscous_rate) {
  const int n = 30;
  const double eta = 0.4, k = 2 * std::numbers::pi / n;
  const sph::Lucy<2> w(3.0);
  double g = 0.0, rho = 0.0;
  for (int sx = -3; sx <= 3; ++sx) {
    for (int sy = -3; sy <= 3; ++sy) {
      const double r = std::hypot(sx, sy);
      rho += w.value(r);
      if (r > 0.0) g += w.minus_derivative_over_r(r) * sy * std::sin(k * sy);
    }
  }
  g /= rho;
  // The Tait liquid's rest density is the lattice's summation density (1.0029), so that it
  // starts at zero pressure: a background pressure on the sliding rows would add a force
  // proportional to their displacement, first order in A, changing the measured rate by ~2%.
  Simulation<2> s = build<2>(square_case(
      n, 1.0, fmt::format("[[terms]]\ntype = \"spam\"\nh = 3.0\n[terms.eos]\ntype = \"tait\"\nrho0 = {:.17g}\nc0 = 5.0\n[terms.viscosity]\nshear = {}", rho, eta)));
  for (std::size_t i = 0; i < s.state.particles(); ++i) s.state.v()(0, Eigen::Index(i)) = 1e-3 * std::sin(k * s.state.x()(1, Eigen::Index(i)));
  const auto amplitude = [&] {
    double a = 0.0;
    for (std::size_t i = 0; i < s.state.particles(); ++i)
      a += 2.0 / double(s.state.particles()) * s.state.v()(0, Eigen::Index(i)) * std::sin(k * s.state.x()(1, Eigen::Index(i)));
    return a;
  };
  const double a0 = amplitude(), t = 20.0, dt = 0.05;
  for (int step = 0; step < int(t / dt); ++step) {
    if (const auto perm = s.system.begin_step(s.state); !perm.empty()) s.integrator->permute(perm);
    s.integrator->step(s.system, s.state, step * dt, dt);
  }
  const double rate = -std::log(amplitude() / a0) / t, lattice = eta * g * g / rho, continuum = eta * k * k / rho;
  BOOST_TEST_MESSAGE("shear wave: rate " << rate << ", lattice SPAM " << lattice << ", continuum " << continuum << " (rho " << rho << ")");
  BOOST_TEST(rate == lattice, boost::test_tools::tolerance(0.001));
  BOOST_TEST(rate == continuum, boost::test_tools::tolerance(0.05));  // 3.9% low at k h = 0.63
}

// The particles' own shear rigidity. A fluid has none; SPAM's pressure term on a lattice has some.
// Displace a square lattice of an ideal gas at uniform pressure p by u_x = xi sin(k y_i), k along
// y: the density and the pressure change at second order in xi only (the wave is transverse),
// so the accelerations are the linearised pressure term,
//   a_x,i = -(2 p m / rho^2) sum_j H_xx(r_ij) (u_i - u_j) = -omega^2 u_x,i,
//   omega^2 = (2 p m / rho^2) sum_s H_xx(s) (1 - cos k s_y),   H_xx = d^2 w / dx^2,
// over the lattice vectors s (the sine part cancels between s and -s), with rho = sum_s m w(|s|).
// A positive omega^2 is a shear modulus G = rho omega^2 / k^2 in the long-wave limit, where
// omega^2 -> (p m / rho^2) k^2 sum_s H_xx(s) s_y^2; its continuum integral, int H_xx y^2 dA,
// vanishes (twice by parts in x), so G is the lattice's alone, and its sign depends on h / dp:
// with Lucy's kernel, G = 0.0102 p at h = 3 (small.toml's lattice, where it holds the conducting
// layer still far above the onset of convection from a small seed: cases/rayleigh-benard) and
// negative at h = 4.5 (the lattice gives way in shear). The kernel and its derivatives are
// written out here, apart from lucy.hpp: w = c (1 + 3 q)(1 - q)^3, q = r / h, c = 5 / (pi h^2),
// w' = -12 c q (1 - q)^2 / h, w'' = -12 c (1 - q)(1 - 3 q) / h^2, and
// H_xx = w'' x^2 / r^2 + (w' / r)(1 - x^2 / r^2). cases/rayleigh-benard/lattice-shear.toml shows
// the wave oscillating at this omega (0.0159) in time.
BOOST_AUTO_TEST_CASE(a_lattice_under_pressure_resists_shear_by_its_kernel_sum) {
  const int n = 40;
  const double k = 2 * std::numbers::pi / n, xi = 1e-6;
  for (const double h : {3.0, 4.5}) {
    BOOST_TEST_CONTEXT("h = " << h) {
      Simulation<2> s = build<2>(square_case(n, 1.0, fmt::format("[[terms]]\ntype = \"spam\"\nh = {}\n[terms.eos]\ntype = \"ideal_gas\"\ngamma = 2.0\n"
                                                                  "[[initial]]\ntype = \"field\"\nname = \"energy\"\nvalue = 1.0\n", h)));
      const double c = 5.0 / (std::numbers::pi * h * h);
      double rho = 0.0, hessian_sum = 0.0;
      const int reach = int(std::ceil(h));
      for (int sx = -reach; sx <= reach; ++sx) {
        for (int sy = -reach; sy <= reach; ++sy) {
          const double r = std::hypot(sx, sy), q = r / h;
          if (q >= 1.0) continue;
          rho += c * (1 + 3 * q) * std::pow(1 - q, 3);
          if (r == 0.0) continue;
          const double d1 = -12 * c * q * (1 - q) * (1 - q) / h, d2 = -12 * c * (1 - q) * (1 - 3 * q) / (h * h);
          const double cos2 = sx * sx / (r * r);
          hessian_sum += (d2 * cos2 + d1 / r * (1 - cos2)) * (1 - std::cos(k * sy));
        }
      }
      const double p = rho;  // (gamma - 1) rho e with e = 1
      const double omega2 = 2 * p / (rho * rho) * hessian_sum;
      for (std::size_t i = 0; i < s.state.particles(); ++i) s.state.x()(0, Eigen::Index(i)) += xi * std::sin(k * s.state.x()(1, Eigen::Index(i)));
      const State<2> f = rates(s);
      double worst = 0.0, largest = 0.0, across = 0.0;
      for (std::size_t i = 0; i < s.state.particles(); ++i) {
        const double u = xi * std::sin(k * s.state.x()(1, Eigen::Index(i)));
        worst = std::max(worst, std::abs(f.v()(0, Eigen::Index(i)) + omega2 * u));
        largest = std::max(largest, std::abs(f.v()(0, Eigen::Index(i))));
        across = std::max(across, std::abs(f.v()(1, Eigen::Index(i))));
      }
      BOOST_TEST_MESSAGE("h = " << h << ": rho " << rho << ", omega^2 " << omega2 << " (G / p = " << rho * omega2 / (k * k * p)
                                << "), largest rate " << largest << ", largest difference " << worst << ", largest y rate " << across);
      // The x rates are odd in xi (the mirror x -> -x turns xi into -xi), so the next order is
      // xi^3: relative 3e-5 measured at xi = 1e-5, 3e-7 at 1e-6 (omega^2 is a residual of terms a
      // thousand times larger, which the cubic term is not); the pressure sums' round-off, 1e-16
      // of terms ~1 against omega^2 xi ~ 2.5e-10, is 4e-6 relative (measured). The y rates are of
      // second order, (xi k)^2 ~ 2.5e-14 of the density varying along y: below round-off.
      BOOST_TEST(worst <= 1e-4 * largest);
      BOOST_TEST(across <= 1e-4 * largest);
      BOOST_TEST((h == 3.0 ? omega2 > 0.0 : omega2 < 0.0));
    }
  }
}

// The pair form of viscosity (viscosity.hpp) on a perfect lattice at rest density: a velocity
// mode v_x = A sin(k . x_i) decays at the rate
//   lambda = (m / rho^2) sum_s F(|s|) [a + b s_x^2 / |s|^2] (1 - cos k . s),  F = -w'(r) / r,
// summed over the lattice vectors s (the sine part cancels between s and -s, and so does the
// y component, odd in s_x), with rho = sum_s m w(|s|). The term's rates must be -lambda v_x at
// every particle (round-off: 1e-12 of the largest), with a phase (sin(k . x + 0.3)), for shear (k along y) and compression (k
// along x) waves and the row-to-row mode k = pi / spacing, in 2D on the square lattice and in 3D
// on fcc, with both a shear and a bulk viscosity, so that a and b are both tested. The tensor
// form gives the row-to-row mode no rate at all (its velocity gradient vanishes at every
// particle): the mode the Poiseuille benchmark showed.
template <int D>
void check_pair_viscosity_rates(const std::string& scene, double h, const Vec<D>& k, double eta, double zeta) {
  for (const std::string form : {"pair", "tensor"}) {
    Simulation<D> s = build<D>(scene + fmt::format("[terms.viscosity]\nshear = {}\nbulk = {}\nform = \"{}\"\n", eta, zeta, form));
    // Amplitude 1: the rates are linear in v, and the round-off of the pressure's sums (p / rho^2 ~
    // 0.3 here, cancelling between s and -s) stays far below the viscous rates.
    for (std::size_t i = 0; i < s.state.particles(); ++i) s.state.v()(0, Eigen::Index(i)) = std::sin(k.dot(s.state.x().col(Eigen::Index(i))) + 0.3);
    const State<D> f = rates(s);
    // The lattice sums around particle 0, by brute force over the periodic box.
    const sph::Lucy<D> w(h);
    const double a = D == 2 ? 2 * eta - zeta : 5 * eta / 3 - zeta, b = D == 2 ? 4 * zeta : 5 * (zeta + eta / 3);
    double rho = 0.0, sum = 0.0;
    for (std::size_t j = 0; j < s.state.particles(); ++j) {
      const Vec<D> r = s.system.box().minimum_image(Vec<D>(s.state.x().col(0) - s.state.x().col(Eigen::Index(j))));
      rho += w.value(r.norm());
      if (j > 0) sum += w.minus_derivative_over_r(r.norm()) * (a + b * r[0] * r[0] / r.squaredNorm()) * (1 - std::cos(k.dot(r)));
    }
    const double lambda = sum / (rho * rho);
    double worst = 0.0, largest = 0.0;
    for (std::size_t i = 0; i < s.state.particles(); ++i) {
      const Vec<D> expected = -lambda * s.state.v().col(Eigen::Index(i));
      worst = std::max(worst, (f.v().col(Eigen::Index(i)) - expected).cwiseAbs().maxCoeff());
      largest = std::max(largest, f.v().col(Eigen::Index(i)).cwiseAbs().maxCoeff());
    }
    BOOST_TEST_MESSAGE(D << "D, " << form << " form, k = " << k.transpose() << ": lattice rate " << lambda << ", largest rate " << largest
                          << ", largest difference " << worst);
    if (form == "pair") {
      BOOST_TEST(lambda > 0.0);
      BOOST_TEST(worst <= 1e-12 * largest);
    } else if (std::abs(k.maxCoeff() - std::numbers::pi) < 1e-12) {
      BOOST_TEST(largest < 1e-12 * lambda);  // the row-to-row mode: no rate
    }
  }
}

BOOST_AUTO_TEST_CASE(pair_viscosity_rates_are_the_lattice_sums) {
  const std::string liquid = tait_liquid();
  const std::string square = square_case(30, 1.0, liquid);
  const double k = 2 * std::numbers::pi / 30;
  check_pair_viscosity_rates<2>(square, 3.0, Vec<2>(0.0, k), 0.4, 0.3);                // shear wave
  check_pair_viscosity_rates<2>(square, 3.0, Vec<2>(k, 0.0), 0.4, 0.3);                // compression wave
  check_pair_viscosity_rates<2>(square, 3.0, Vec<2>(0.0, std::numbers::pi), 0.4, 0.0);  // rows moving alternately
  // In 3D, 500 particles on an fcc lattice (cube side a = 1.5874, density 1) in a periodic cube of
  // side 5a, h = 2.5: shear along z, compression along x, and alternate (001) planes (spacing a / 2).
  const std::string fcc = "[case]\nname = \"t\"\ndimension = 3\n[particles]\nlattice = \"fcc\"\ncells = [5, 5, 5]\ndensity = 1.0\n[box]\n"
                          "periodic = [true, true, true]\n[[terms]]\ntype = \"spam\"\nh = 2.5\n[terms.eos]\ntype = \"tait\"\nrho0 = 1.0\nc0 = 5.0\n"
                          "[integrator]\ntype = \"rk4\"\ndt = 0.05\n[[stages]]\nname = \"run\"\nduration = 1.0\nthermo_interval = 1.0\n";
  const double a = std::cbrt(4.0), k3 = 2 * std::numbers::pi / (5 * a);
  check_pair_viscosity_rates<3>(fcc, 2.5, Vec<3>(0.0, 0.0, k3), 0.4, 0.3);
  check_pair_viscosity_rates<3>(fcc, 2.5, Vec<3>(k3, 0.0, 0.0), 0.4, 0.3);
  check_pair_viscosity_rates<3>(fcc, 2.5, Vec<3>(0.0, 0.0, 2 * std::numbers::pi / a), 0.4, 0.3);
}

// The pair form's continuum limit: for long waves the lattice rates above are nu k^2 (shear) and
// (zeta + 2 (1 - 1/D) eta) k^2 / rho (compression), the Navier-Stokes rates of the tensor form's
// stress. Computed from the lattice sums at k = 0.02 (k h <= 0.12: the (k h)^2 correction is below
// 1e-3). They approach the continuum as the lattice's quadrature of the kernel's moments does.
// Without bulk viscosity in 2D (Morris's form) only the second moment enters, within 0.5% of its
// integral at h = 3 (test_kernels; measured 0.2% here). The bulk part (b) reads the fourth moment,
// which the square and fcc lattices give anisotropically at small h/dp (square lattice, h = 3,
// zeta = 0.3: the shear rate 2.4% low, the compression rate 1.0% high; fcc, h = 2.5: 2.1% high,
// 1.6% low), converging as h/dp grows: 0.5% allowed at h = 6 (square; measured 0.17% and 0.09%) and
// h = 4 (fcc; 0.20%, 0.16%). A coefficient off by 5%, or b's D + 2 in place of D, would fail.
template <int D>
void check_pair_viscosity_limit(const std::vector<Vec<D>>& lattice, double h, double zeta) {
  const sph::Lucy<D> w(h);
  const double eta = 0.4, kk = 0.02;
  const double a = D == 2 ? 2 * eta - zeta : 5 * eta / 3 - zeta, b = D == 2 ? 4 * zeta : 5 * (zeta + eta / 3);
  double rho = 0.0, shear = 0.0, compression = 0.0;
  for (const Vec<D>& r : lattice) {
    rho += w.value(r.norm());
    if (r.squaredNorm() == 0.0) continue;
    const double F = w.minus_derivative_over_r(r.norm()), e2 = r[0] * r[0] / r.squaredNorm();
    shear += F * (a + b * e2) * (1 - std::cos(kk * r[D - 1]));
    compression += F * (a + b * e2) * (1 - std::cos(kk * r[0]));
  }
  const double nu = eta / rho, longitudinal = (zeta + 2 * (1 - 1.0 / D) * eta) / rho;
  BOOST_TEST_MESSAGE(D << "D pair viscosity, h = " << h << ", zeta = " << zeta << ", long waves: shear " << shear / (rho * rho) / (nu * kk * kk) << ", compression "
                        << compression / (rho * rho) / (longitudinal * kk * kk) << " of the continuum rates");
  BOOST_TEST(shear / (rho * rho) == nu * kk * kk, boost::test_tools::tolerance(0.005));
  BOOST_TEST(compression / (rho * rho) == longitudinal * kk * kk, boost::test_tools::tolerance(0.005));
}

BOOST_AUTO_TEST_CASE(pair_viscosity_has_the_navier_stokes_limit) {
  std::vector<Vec<2>> square;
  for (int p = -6; p <= 6; ++p)
    for (int q = -6; q <= 6; ++q) square.emplace_back(p, q);
  check_pair_viscosity_limit<2>(square, 3.0, 0.0);
  check_pair_viscosity_limit<2>(square, 6.0, 0.3);
  std::vector<Vec<3>> fcc;
  const double a = std::cbrt(4.0);  // density 1
  for (int p = -4; p <= 4; ++p)
    for (int q = -4; q <= 4; ++q)
      for (int r = -4; r <= 4; ++r)
        for (const Vec<3>& basis : {Vec<3>(0, 0, 0), Vec<3>(0.5, 0.5, 0), Vec<3>(0.5, 0, 0.5), Vec<3>(0, 0.5, 0.5)}) fcc.push_back(a * (Vec<3>(p, q, r) + basis));
  check_pair_viscosity_limit<3>(fcc, 4.0, 0.3);
}

namespace {
// A 2D lattice n x n at spacing 1, periodic in x, between mirror walls at y = 0 and y = n that
// lie half a spacing beyond the outermost rows, so that the images continue the lattice.
std::string walled_case(int n, const std::string& eos, const std::string& extra_spam, const std::string& more_terms,
                        const std::string& bottom = "", const std::string& top = "") {
  return square_case(n, 1.0, fmt::format(R"([[terms]]
type = "spam"
h = 3.0
{1}
[terms.eos]
{0}
[[terms.mirrors]]
normal = [0.0, 1.0]
offset = 0.0
{3}
[[terms.mirrors]]
normal = [0.0, -1.0]
offset = -{5}
{4}
{2})",
                                         eos, extra_spam, more_terms, bottom, top, n),
                     "[true, false]");
}
}  // namespace

// Mirror images continue a lattice across a wall half a spacing beyond its last row: with them
// every particle's summation density is that of the unbounded (periodic) lattice, and a liquid
// at rest feels no force at the walls; without them the rows at a wall see half the neighbours.
BOOST_AUTO_TEST_CASE(mirror_walls_leave_no_surface) {
  Simulation<2> walled = build<2>(walled_case(16, "type = \"tait\"\nrho0 = 1.0\nc0 = 5.0", "", ""));
  Simulation<2> periodic = build<2>(square_case(16, 1.0, tait_liquid()));
  const auto density = [](Simulation<2>& s) {
    State<2> f(s.state.particles(), s.state.layout());
    s.system.rates(0.0, s.state, f);  // builds the neighbour list
    for (const auto& [name, values] : s.system.particle_arrays(0.0, s.state))
      if (name == "density") return std::make_pair(values, f);
    throw std::logic_error("no density");
  };
  const auto [rho_w, f_w] = density(walled);
  const auto [rho_p, f_p] = density(periodic);
  double worst = 0.0;
  for (std::size_t i = 0; i < rho_w.size(); ++i) worst = std::max(worst, std::abs(rho_w[i] / rho_p[i] - 1.0));
  BOOST_TEST(worst < 1e-13);  // the same sums, in another order
  BOOST_TEST(f_w.v().cwiseAbs().maxCoeff() < 1e-12);
}

// A corner image's velocity where one of its walls moves (a cavity's lid over a side wall): the
// reflections do not commute (2U + v one way round, v - 2U the other), so the image takes their
// mean, whichever order the case lists its walls in; walls at rest keep the single reflection's
// value (v for two no-slip walls), bit for bit.
BOOST_AUTO_TEST_CASE(corner_images_of_a_moving_wall_do_not_depend_on_the_walls_order) {
  const sph::Mirror side{{1.0, 0.0}, 0.0, true, {}, {}}, lid{{0.0, -1.0}, -50.0, true, {1.0, 0.0}, {}}, floor{{0.0, 1.0}, 0.0, true, {}, {}};
  const Vec<2> v(0.3, -0.2);
  const auto corner = [&](const sph::Mirror& a, const sph::Mirror& b) {
    const auto m = sph::make_mirrors<2>({a, b});
    BOOST_REQUIRE(m.corners.size() == 1u);
    return m.corners[0].velocity(v);
  };
  const Vec<2> one = corner(side, lid), other = corner(lid, side);
  BOOST_TEST((one - other).norm() == 0.0);
  BOOST_TEST((one - v).norm() < 1e-15);
  BOOST_TEST((corner(side, floor) - v).norm() == 0.0);
  // Its position is the double reflection either way.
  BOOST_TEST((sph::make_mirrors<2>({side, lid}).corners[0].position(Vec<2>(1.0, 49.0)) - Vec<2>(-1.0, 51.0)).norm() < 1e-12);
}

// Density diffusion (diffusion.hpp) on particles at rest (so the continuity term is zero), no
// gravity: the density rates must be drho_i/dt = sum_j (m / rho_j) 2 delta (h/2) c0 (rho_j - rho_i)
// F(r_ij), summed here by brute force over the periodic lattice (1e-12 of the largest rate: the
// same sums in another order), for a density wave rho = 1 + A sin(k x + 0.3), A = 0.01, at two
// wavelengths. For long waves the rate is the continuum diffusion delta (h/2) c0 k^2: the
// lattice rate 2 delta (h/2) c0 sum_s F(s) (1 - cos k s_x) within 1% of it at k h = 0.63 (the
// lattice's second moment at h = 3 is within 0.5%, test_kernels; the (k h)^2 correction another
// 0.5%; measured 0.8% low). Volume is kept: sum_i V_i drho_i/dt = 0 to round-off, on a scrambled
// configuration with random densities.
BOOST_AUTO_TEST_CASE(density_diffusion_is_a_pair_laplacian) {
  const std::string liquid = "[[terms]]\ntype = \"spam\"\nh = 3.0\ndensity = \"continuity\"\n[terms.eos]\ntype = \"tait\"\nrho0 = 1.0\nc0 = 5.0\n"
                             "[terms.density_diffusion]\ndelta = 0.1\n[[terms]]\ntype = \"fixed\"\ngroups = [\"all\"]\n";
  const double c0 = 5.0, delta = 0.1, h = 3.0, coefficient = 2 * delta * 0.5 * h * c0;
  const sph::Lucy<2> w(h);
  for (const double k : {2 * std::numbers::pi / 30, 2 * std::numbers::pi / 3}) {
    Simulation<2> s = build<2>(square_case(30, 1.0, liquid));
    auto rho = s.state.field(s.state.field_index("density"));
    for (std::size_t i = 0; i < rho.size(); ++i) rho[i] = 1.0 + 0.01 * std::sin(k * s.state.x()(0, Eigen::Index(i)) + 0.3);
    const State<2> f = rates(s);
    const auto drho = f.field(f.field_index("density"));
    double worst = 0.0, largest = 0.0;
    for (std::size_t i = 0; i < rho.size(); ++i) {
      double expected = 0.0;
      for (std::size_t j = 0; j < rho.size(); ++j) {
        const Vec<2> r = s.system.box().minimum_image(Vec<2>(s.state.x().col(Eigen::Index(i)) - s.state.x().col(Eigen::Index(j))));
        if (j != i) expected += coefficient * (rho[j] - rho[i]) * w.minus_derivative_over_r(r.norm()) / rho[j];
      }
      worst = std::max(worst, std::abs(drho[i] - expected));
      largest = std::max(largest, std::abs(drho[i]));
    }
    double sum = 0.0;
    for (int p = -3; p <= 3; ++p)
      for (int q = -3; q <= 3; ++q)
        if (p || q) sum += w.minus_derivative_over_r(std::hypot(p, q)) * (1 - std::cos(k * p));
    const double lattice = coefficient * sum, continuum = delta * 0.5 * h * c0 * k * k;
    BOOST_TEST_MESSAGE("density diffusion, k = " << k << ": lattice rate " << lattice << ", continuum " << continuum << "; largest rate " << largest
                                                  << ", largest difference from the pair sums " << worst);
    BOOST_TEST(largest > 0.0);
    BOOST_TEST(worst <= 1e-12 * largest);
    if (k < 1.0) BOOST_TEST(lattice == continuum, boost::test_tools::tolerance(0.01));
  }
  Simulation<2> s = build<2>(square_case(12, 1.0, liquid));
  scramble(s, 0.2, 0.0);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.95, 1.05);
  auto rho = s.state.field(s.state.field_index("density"));
  for (double& r : rho) r = u(rng);
  const State<2> f = rates(s);
  const auto drho = f.field(f.field_index("density"));
  double volume = 0.0, size = 0.0;
  for (std::size_t i = 0; i < rho.size(); ++i) volume += drho[i] / rho[i], size += std::abs(drho[i] / rho[i]);
  BOOST_TEST(std::abs(volume) < 1e-13 * size);
}

// The hydrostatic correction at a wall: a Tait liquid at rest above a mirror floor under
// gravity, its continuity density the hydrostatic profile (dp = c^2 drho = -rho g dy). The pair
// terms subtract the hydrostatic difference, and the floor's images carry the density of their
// depth (mirrors.hpp), so the bottom rows' diffusion vanishes up to the profile's curvature over
// a kernel range, O(g h / c0^2)^2: below 1e-2 of the rate the same rows get from plain delta-SPH
// (hydrostatic = false: images copying their originals' density, no correction).
BOOST_AUTO_TEST_CASE(density_diffusion_leaves_a_hydrostatic_floor_alone) {
  const double g = 0.05, c0 = 10.0;
  const auto bottom_rate = [&](bool hydrostatic) {
    Simulation<2> s = build<2>(walled_case(16, "type = \"tait\"\nrho0 = 1.0\nc0 = 10.0",
                                           fmt::format("density = \"continuity\"\n[terms.density_diffusion]\ndelta = 0.1\nhydrostatic = {}\n"
                                                       "[terms.gravity]\nacceleration = [0.0, -{}]",
                                                       hydrostatic, g),
                                           "[[terms]]\ntype = \"fixed\"\ngroups = [\"all\"]"));
    auto rho = s.state.field(s.state.field_index("density"));
    // dp = c^2 drho = -rho g dy with Tait's c^2 = c0^2 rho^6: rho^6 = 1 + 6 g (16 - y) / c0^2.
    for (std::size_t i = 0; i < rho.size(); ++i) rho[i] = std::pow(1.0 + 6.0 * g * (16.0 - s.state.x()(1, Eigen::Index(i))) / (c0 * c0), 1.0 / 6.0);
    const State<2> f = rates(s);
    const auto drho = f.field(f.field_index("density"));
    double worst = 0.0;
    for (std::size_t i = 0; i < rho.size(); ++i)
      if (s.state.x()(1, Eigen::Index(i)) < 3.0) worst = std::max(worst, std::abs(drho[i]));
    return worst;
  };
  const double corrected = bottom_rate(true), copied = bottom_rate(false);
  BOOST_TEST_MESSAGE("density diffusion at a floor: bottom rows' rate " << corrected << " with the hydrostatic images, " << copied << " without");
  BOOST_TEST(copied > 0.0);
  BOOST_TEST(corrected < 1e-2 * copied);
}

// Conduction between mirror walls at kT = 1 (y = 0) and kT = 2 (y = H = 16), particles held
// fixed (ideal gas, gamma = 2, kappa = 1, D_T = 1): the images continue a linear profile
// exactly, so T = 1 + y / H is the steady state, reached from T = 1.5 after t = 400 (the slowest
// mode, wavelength 2H, decays as exp(-D_T (pi / H)^2 t) = exp(-15)).
BOOST_AUTO_TEST_CASE(walls_at_two_temperatures_give_the_fourier_profile, *boost::unit_test::label("long")) {
  const int n = 16;
  Simulation<2> s = build<2>(walled_case(n, "type = \"ideal_gas\"\ngamma = 2.0", "[terms.conduction]\nkappa = 1.0",
                                         "[[terms]]\ntype = \"fixed\"\ngroups = [\"all\"]\n[[initial]]\ntype = \"field\"\nname = \"energy\"\nvalue = 1.5",
                                         "temperature = 1.0", "temperature = 2.0"));
  const double dt = 0.1;
  for (int step = 0; step < 4000; ++step) s.integrator->step(s.system, s.state, step * dt, dt);
  const auto e = s.state.field(s.state.field_index("energy"));
  double worst = 0.0;
  for (std::size_t i = 0; i < e.size(); ++i) worst = std::max(worst, std::abs(e[i] - (1.0 + s.state.x()(1, Eigen::Index(i)) / n)));
  BOOST_TEST_MESSAGE("largest deviation from the linear profile: " << worst);
  BOOST_TEST(worst < 1e-5);
  // The heat through the walls: in at the hot wall what goes out at the cold one, and for the
  // fluid at rest the Nusselt number is 1 up to the lattice sums of the pair heat term (within
  // half a percent of their integrals at h = 3, test_kernels): 1% allowed (measured 0.995).
  double in = 0.0, out = 0.0, nusselt = 0.0;
  for (const auto& [name, value] : s.system.observables(0.0, s.state)) {
    if (name == "wall_heat_0") out = value;  // the bottom wall, kT = 1: the cold one
    if (name == "wall_heat_1") in = value;
    if (name == "nusselt") nusselt = value;
  }
  BOOST_TEST_MESSAGE("heat in " << in << ", out " << out << ", Nusselt number " << nusselt);
  BOOST_TEST(in > 0.0);
  BOOST_TEST(std::abs(in + out) < 1e-10 * in);
  BOOST_TEST(nusselt == 1.0, boost::test_tools::tolerance(0.01));
}

// A gas layer in its conducting state, at rest between walls at kT = 1.5 (y = 0) and 0.5
// (y = H = 16), T linear, uniform density, in the field g = dT / H that makes it hydrostatic
// (dp/dy = rho dT/dy = -rho g): the images carry the mirrored temperature into their pressure, so
// the rows at the walls feel the bulk's pressure gradient, and every particle's pressure force
// balances gravity up to the lattice sums (the moment sum_j x_ij grad_i w_ij of the square lattice
// at h = 3 is within half a percent of its integral; 1% of g allowed; measured 0.2%). Images at
// the particles' own temperature leave a wall row 0.6 g out of balance (0.039 with g = 0.0625).
BOOST_AUTO_TEST_CASE(walls_hold_a_hydrostatic_gas_layer) {
  const int n = 16;
  const double g = 1.0 / n;
  Simulation<2> s = build<2>(walled_case(
      n, "type = \"ideal_gas\"\ngamma = 2.0", fmt::format("[terms.gravity]\nacceleration = [0.0, {}]", -g),
      fmt::format("[[initial]]\ntype = \"field\"\nname = \"energy\"\nvalue = 1.5\ngradient = [0.0, {}]", -g), "temperature = 1.5",
      "temperature = 0.5"));
  const State<2> f = rates(s);
  const double worst = f.v().cwiseAbs().maxCoeff();
  BOOST_TEST_MESSAGE("largest acceleration of the hydrostatic layer: " << worst << " (g = " << g << ")");
  BOOST_TEST(worst < 0.01 * g);
}

// Eq. 31b is the time derivative of the summation density (Eq. 30a): with density = continuity
// the rate of the density field equals d/dt sum_j m w_ij along dx/dt = v, here by central
// differences of the summation density of a second, otherwise identical fluid (step 1e-6:
// agreement to ~1e-9 relative; 1e-7 allowed). The field itself starts as the summation density.
BOOST_AUTO_TEST_CASE(continuity_is_the_rate_of_the_summation_density) {
  const std::string eos = "[terms.eos]\ntype = \"polytrope\"";
  Simulation<2> cont = build<2>(square_case(10, 1.0, "[[terms]]\ntype = \"spam\"\nh = 2.5\ndensity = \"continuity\"\n" + eos));
  Simulation<2> sum = build<2>(square_case(10, 1.0, "[[terms]]\ntype = \"spam\"\nh = 2.5\n" + eos));
  scramble(cont, 0.25, 0.5);
  scramble(sum, 0.25, 0.5);
  cont.system.prepare(cont.state);  // the density field from the scrambled positions
  const auto density = [](Simulation<2>& s, const State<2>& y) {
    for (auto& [name, values] : s.system.particle_arrays(0.0, y))
      if (name == "density") return values;
    throw std::logic_error("no density");
  };
  const std::vector<double> rho0 = density(sum, sum.state);
  const auto field = cont.state.field(cont.state.field_index("density"));
  for (std::size_t i = 0; i < rho0.size(); ++i) BOOST_TEST(field[i] == rho0[i], boost::test_tools::tolerance(1e-14));
  const State<2> f = rates(cont);
  const double eps = 1e-6;
  State<2> plus = sum.state, minus = sum.state;
  plus.x() += eps * sum.state.v();
  minus.x() -= eps * sum.state.v();
  const std::vector<double> rp = density(sum, plus), rm = density(sum, minus);
  const auto drho = f.field(f.field_index("density"));
  double worst = 0.0, scale = 0.0;
  for (std::size_t i = 0; i < rp.size(); ++i) {
    worst = std::max(worst, std::abs(drho[i] - (rp[i] - rm[i]) / (2 * eps)));
    scale = std::max(scale, std::abs(drho[i]));
  }
  BOOST_TEST(worst < 1e-7 * scale);
}

// The gradient library (sph/gradient.hpp) on linear fields f = a.x and u = B x over an open
// square lattice, at the particles more than h from its edges: on a lattice
// sum_j (x_j - x_i) (grad_i w_ij)^T = (sum_s s_x^2 (-w'(s)/s)) I, the lattice sum of an integral
// that is 1 (by parts from the normalisation), so the gradients are a and B^T times that sum over
// rho_i; both lattice sums are within half a percent of 1 at h = 3 (test_kernels), so 1%
// (measured 0.2%).
BOOST_AUTO_TEST_CASE(gradients_of_linear_fields) {
  Simulation<2> s = build<2>(square_case(20, 1.0, "[[terms]]\ntype = \"spam\"\nh = 3.0\n[terms.eos]\ntype = \"polytrope\""));
  const sph::Lucy<2> w(3.0);
  // An open box around the lattice: no periodic images.
  Box<2> box = s.system.box();
  box.periodic = {false, false};
  NeighbourList<2> list(3.0, 0.0);
  list.build(box, std::as_const(s.state).x());
  const Context<2> c{box, s.system.particles(), &list, 1.0, 0.0};
  std::vector<double> rho(s.state.particles(), w.value(0.0));
  sph::for_pairs_within(c, s.state, 3.0, [&](std::size_t i, std::size_t j, const Vec<2>&, double r2) {
    rho[i] += w.value(std::sqrt(r2));
    rho[j] += w.value(std::sqrt(r2));
  });
  const Vec<2> a(0.7, -1.3);
  Eigen::Matrix2d B;
  B << 0.2, -0.5, 1.1, 0.3;
  std::vector<double> f(s.state.particles());
  Columns<2> u(2, Eigen::Index(s.state.particles()));
  for (std::size_t i = 0; i < f.size(); ++i) {
    f[i] = a.dot(s.state.x().col(Eigen::Index(i)));
    u.col(Eigen::Index(i)) = B * s.state.x().col(Eigen::Index(i));
  }
  const auto gf = sph::gradient(c, s.state, w, rho, f);
  const auto gu = sph::gradient(c, s.state, w, rho, u);
  double worst_f = 0.0, worst_u = 0.0;
  int inside = 0;
  for (std::size_t i = 0; i < f.size(); ++i) {
    const Vec<2> x = s.state.x().col(Eigen::Index(i));
    if (x.minCoeff() < 3.5 || x.maxCoeff() > 16.5) continue;
    worst_f = std::max(worst_f, (gf[i] - a).norm() / a.norm());
    worst_u = std::max(worst_u, (gu[i] - B.transpose()).norm() / B.norm());
    ++inside;
  }
  BOOST_TEST_MESSAGE(inside << " interior particles: relative gradient errors " << worst_f << " (scalar), " << worst_u << " (vector)");
  BOOST_TEST(inside > 100);
  BOOST_TEST(worst_f < 0.01);
  BOOST_TEST(worst_u < 0.01);
}

// A free-slip wall of any orientation pushes only along its normal: for a fluid at rest the
// image forces on i (from j') and on j (from i') are mirror images, and their sum, like each
// self-image force, is normal to the wall. Here a wall at 30 degrees to the axes, below a
// scrambled patch of Tait liquid: the total force's tangential part vanishes to round-off while
// its normal part does not.
BOOST_AUTO_TEST_CASE(a_tilted_free_slip_wall_pushes_along_its_normal) {
  const double angle = std::numbers::pi / 6;
  const Vec<2> n(-std::sin(angle), std::cos(angle));  // the wall's unit normal, into the fluid
  // An open box (periodic images would break the mirror symmetry) with every particle on the
  // fluid side: the lattice's lowest n.x is -7.32, and the scramble moves it by at most 0.28.
  const std::string wall = fmt::format("[[terms.mirrors]]\nnormal = [{}, {}]\noffset = -7.9\ncondition = \"free_slip\"", n[0], n[1]);
  Simulation<2> s = build<2>(square_case(16, 1.0, tait_liquid(wall), "[false, false]"));
  scramble(s, 0.2, 0.0);
  const State<2> f = rates(s);
  const Vec<2> total = f.v().rowwise().sum();
  const Vec<2> t(n[1], -n[0]);
  BOOST_TEST_MESSAGE("total wall force: normal " << total.dot(n) << ", tangential " << total.dot(t));
  BOOST_TEST(std::abs(total.dot(n)) > 1.0);
  BOOST_TEST(std::abs(total.dot(t)) < 1e-12 * f.v().cwiseAbs().sum());
}

// Slip against no-slip: the same tilted wall below a viscous liquid streaming along it at U. A
// free-slip image carries R v = v (v is tangential), a no-slip image of a wall moving at u carries
// 2u - v: so a free-slip wall, and a no-slip wall moving with the stream, leave every velocity
// difference zero and exert no tangential force (round-off), while a no-slip wall at rest sees
// the images stream at -U and drags the liquid back (the pressure's pull is normal in each case,
// as above). Both viscosity forms.
BOOST_AUTO_TEST_CASE(no_slip_walls_drag_a_stream_that_free_slip_and_comoving_walls_leave_alone) {
  const double angle = std::numbers::pi / 6, U = 0.3;
  const Vec<2> n(-std::sin(angle), std::cos(angle)), t(n[1], -n[0]);
  for (const std::string form : {"tensor", "pair"}) {
    const auto tangential = [&](const std::string& condition) {
      const std::string terms = tait_liquid(fmt::format("[terms.viscosity]\nshear = 0.5\nform = \"{}\"\n[[terms.mirrors]]\nnormal = [{}, {}]\n"
                                                        "offset = -7.9\n{}",
                                                        form, n[0], n[1], condition));
      Simulation<2> s = build<2>(square_case(16, 1.0, terms, "[false, false]"));
      scramble(s, 0.2, 0.0);
      for (std::size_t i = 0; i < s.state.particles(); ++i) s.state.v().col(Eigen::Index(i)) = U * t;
      const State<2> f = rates(s);
      return std::pair{f.v().rowwise().sum().dot(t), f.v().cwiseAbs().sum()};
    };
    const auto [slip, slip_scale] = tangential("condition = \"free_slip\"");
    const auto [moving, moving_scale] = tangential(fmt::format("condition = \"no_slip\"\nvelocity = [{}, {}]", U * t[0], U * t[1]));
    const auto [at_rest, rest_scale] = tangential("condition = \"no_slip\"");
    BOOST_TEST_MESSAGE(form << " form: tangential wall force, free slip " << slip << ", no-slip moving with the stream " << moving
                            << ", no-slip at rest " << at_rest << " (the forces' absolute sum " << rest_scale << ")");
    BOOST_TEST(std::abs(slip) < 1e-12 * slip_scale);
    BOOST_TEST(std::abs(moving) < 1e-12 * moving_scale);
    // Against the stream, and far above round-off: measured -0.099 (tensor), -0.255 (pair) in
    // units where the forces' absolute sum is 420: the bound, 0.04, is 2.4 times below the smaller.
    BOOST_TEST(at_rest < -1e-4 * rest_scale);
  }
}

// Particle shifting (shifting.hpp) against a brute-force sum over every minimum-image pair of a
// periodic box: on a scrambled configuration with random velocities and random continuity
// densities, dx_i/dt - v_i must be -A h_s U sum_j (m / rho_j) [1 + R (w_ij / w(dp))^n] grad_i w_ij,
// U the fastest speed (Sun et al.) or each particle's own (Lind et al.), to 1e-12 of the largest
// shift (the same sums in another order). On the unscrambled lattice moving uniformly the
// concentration gradient vanishes by symmetry: no shift (1e-12 of U). Shifting changes dx/dt
// alone: the other rates are those of the same model without it (coefficient 0), to round-off
// (the model without it may take the pressure-only loop, whose sums have another order).
BOOST_AUTO_TEST_CASE(shifting_drifts_down_the_concentration_gradient) {
  const double h = 3.0, A = 1.5, R = 0.2, n = 4.0, dp = 1.0;
  for (const std::string speed : {"fastest", "own"}) {
  // Without a surface threshold the motion loop adds the shift pair by pair; with one (here too
  // low to cut any particle) a pass of its own sums it.
  for (const std::string surface : {"", "surface = 1e-9\n"}) {
    BOOST_TEST_CONTEXT("speed " << speed << ", " << (surface.empty() ? "pair by pair" : "its own pass")) {
      const auto with_coefficient = [&](double a) {
        return fmt::format(
            "[[terms]]\ntype = \"spam\"\nkernel = \"wendland_c2\"\nh = {}\ndensity = \"continuity\"\n[terms.eos]\ntype = \"tait\"\nrho0 = 1.0\nc0 = 5.0\n"
            "[terms.shifting]\nspacing = {}\ncoefficient = {}\nspeed = \"{}\"\n{}",
            h, dp, a, speed, surface);
      };
      const std::string terms = with_coefficient(A);
      Simulation<2> still = build<2>(square_case(12, dp, terms));
      for (std::size_t i = 0; i < still.state.particles(); ++i) still.state.v().col(Eigen::Index(i)) = Vec<2>(0.3, -0.1);
      const State<2> f0 = rates(still);
      BOOST_TEST((f0.x() - still.state.v()).cwiseAbs().maxCoeff() < 1e-12 * 0.3);

      Simulation<2> s = build<2>(square_case(12, dp, terms));
      scramble(s, 0.3, 0.5);
      std::mt19937_64 rng(11);
      std::uniform_real_distribution<double> u(0.9, 1.1);
      for (double& rho : s.state.field(s.state.field_index("density"))) rho = u(rng);
      const State<2> f = rates(s);
      const sph::WendlandC2<2> w(h);
      const auto rho = s.state.field(s.state.field_index("density"));
      const double L = 12 * dp, m = s.system.mass();
      const std::size_t N = s.state.particles();
      double fastest = 0.0;
      for (std::size_t i = 0; i < N; ++i) fastest = std::max(fastest, s.state.v().col(Eigen::Index(i)).norm());
      double worst = 0.0, largest = 0.0;
      for (std::size_t i = 0; i < N; ++i) {
        Vec<2> grad = Vec<2>::Zero();
        for (std::size_t j = 0; j < N; ++j) {
          if (j == i) continue;
          Vec<2> r = s.state.x().col(Eigen::Index(i)) - s.state.x().col(Eigen::Index(j));
          for (int a = 0; a < 2; ++a) r[a] -= L * std::round(r[a] / L);
          if (r.norm() >= h) continue;
          grad -= m / rho[j] * (1.0 + R * std::pow(w.value(r.norm()) / w.value(dp), n)) * w.minus_derivative_over_r(r.norm()) * r;
        }
        const double U = speed == "fastest" ? fastest : s.state.v().col(Eigen::Index(i)).norm();
        const Vec<2> expected = -A * 0.5 * h * U * grad;
        const Vec<2> shift = f.x().col(Eigen::Index(i)) - s.state.v().col(Eigen::Index(i));
        worst = std::max(worst, (shift - expected).norm());
        largest = std::max(largest, expected.norm());
      }
      BOOST_TEST(largest > 0.01);
      BOOST_TEST(worst < 1e-12 * largest);

      Simulation<2> off = build<2>(square_case(12, dp, with_coefficient(0.0)));
      scramble(off, 0.3, 0.5);
      std::copy(rho.begin(), rho.end(), off.state.field(off.state.field_index("density")).begin());
      const State<2> g = rates(off);
      BOOST_TEST((g.x() - off.state.v()).cwiseAbs().maxCoeff() == 0.0);
      double differ = 0.0, size = 0.0;
      for (std::size_t k = 2 * N; k < f.data().size(); ++k) {
        differ = std::max(differ, std::abs(f.data()[k] - g.data()[k]));
        size = std::max(size, std::abs(f.data()[k]));
      }
      BOOST_TEST(differ <= 1e-13 * size);
    }
  }
  }
}

// The continuity of the shift (correct_density): with it, drho_i/dt gains
// sum_j m_j (dx_s,i - dx_s,j) . grad_i w_ij over the model without it (rho_i V_j in place of m_j
// between several materials, as the continuity's own), dx_s the shifts, which are the
// pair-by-pair model's (its own pass sums them in another order); the sum written out here over
// all pairs (minimum image) of a scrambled periodic scene, with each particle's own speed (so
// that the shifts differ from particle to particle) and densities scattered by 10%: one liquid
// on a square lattice, and the two liquids above (Wendland h = 2.5). The same sums in another
// order: 1e-12 of the largest (measured 2e-16 of 0.42 for one liquid, 9e-16 of 2.4 for two); the velocity v in place of
// the shift, a lost partner or the wrong form between materials would be of the order of the term.
void check_shift_continuity(const std::function<std::string(const std::string&)>& scene, double h, double L, bool volumes) {
  const auto model = [&](bool correct) {
    Simulation<2> s = build<2>(scene(fmt::format("[terms.shifting]\nspacing = 1.0\ncoefficient = 1.5\nspeed = \"own\"\ncorrect_density = {}\n", correct)));
    scramble(s, 0.3, 0.5);
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(0.9, 1.1);
    for (double& rho : s.state.field(s.state.field_index("density"))) rho *= u(rng);
    return s;
  };
  Simulation<2> on = model(true), off = model(false);
  const State<2> f = rates(on), g = rates(off);
  const std::size_t N = on.state.particles(), density = on.state.field_index("density");
  const Columns<2> shift = g.x() - off.state.v();
  BOOST_TEST(shift.cwiseAbs().maxCoeff() > 0.01);
  BOOST_TEST((f.x() - g.x()).cwiseAbs().maxCoeff() <= 1e-12 * shift.cwiseAbs().maxCoeff());
  BOOST_TEST((f.v() - g.v()).cwiseAbs().maxCoeff() <= 1e-13 * g.v().cwiseAbs().maxCoeff());
  const sph::WendlandC2<2> w(h);
  const auto& P = on.system.particles();
  const auto mass = [&](std::size_t i) { return P.mass.empty() ? on.system.mass() : P.mass[i]; };
  const auto rho = on.state.field(density);
  double worst = 0.0, largest = 0.0;
  for (std::size_t i = 0; i < N; ++i) {
    double expected = 0.0;
    for (std::size_t j = 0; j < N; ++j) {
      if (j == i) continue;
      Vec<2> r = on.state.x().col(Eigen::Index(i)) - on.state.x().col(Eigen::Index(j));
      for (int a = 0; a < 2; ++a) r[a] -= L * std::round(r[a] / L);
      if (r.norm() >= h) continue;
      const double weight = volumes ? mass(j) / rho[j] * rho[i] : mass(j);
      expected += weight * (shift.col(Eigen::Index(i)) - shift.col(Eigen::Index(j))).dot(-w.minus_derivative_over_r(r.norm()) * r);
    }
    worst = std::max(worst, std::abs(f.field(density)[i] - g.field(density)[i] - expected));
    largest = std::max(largest, std::abs(expected));
  }
  BOOST_TEST_MESSAGE("the continuity of the shift" << (volumes ? " between two liquids" : "") << ": largest " << largest
                                                    << ", against the sum written out " << worst);
  BOOST_TEST(largest > 1e-3);
  BOOST_TEST(worst <= 1e-12 * largest);
}

BOOST_AUTO_TEST_CASE(the_continuity_of_the_shift_is_its_divergence) {
  check_shift_continuity(
      [](const std::string& shifting) {
        return square_case(12, 1.0, "[[terms]]\ntype = \"spam\"\nkernel = \"wendland_c2\"\nh = 3.0\ndensity = \"continuity\"\n[terms.eos]\n"
                                    "type = \"tait\"\nrho0 = 1.0\nc0 = 5.0\n" + shifting);
      },
      3.0, 12.0, false);
  check_shift_continuity(two_liquids, 2.5, 10.0, true);
}

// At a free surface the shift is switched off where div r = sum_j V_j (x_j - x_i).grad_i w_ij
// falls below the threshold: a slab of liquid periodic along x with its top and bottom free has
// div r = 2 (D) in the bulk to the lattice's error, and about 1 on its outer rows. With the
// threshold 1.5 the outer rows are not shifted (dx/dt = v exactly) while the rows inside are.
BOOST_AUTO_TEST_CASE(shifting_leaves_a_free_surface_alone) {
  const std::string terms =
      "[[terms]]\ntype = \"spam\"\nkernel = \"wendland_c2\"\nh = 3.0\n[terms.eos]\ntype = \"tait\"\nrho0 = 1.0\nc0 = 5.0\n"
      "[terms.shifting]\nspacing = 1.0\nsurface = 1.5\n";
  Simulation<2> s = build<2>(square_case(12, 1.0, terms, "[true, false]"));
  scramble(s, 0.1, 0.5);
  const State<2> f = rates(s);
  std::size_t outer_moved = 0, inner_moved = 0, inner = 0;
  for (std::size_t i = 0; i < s.state.particles(); ++i) {
    const double y = s.state.x()(1, Eigen::Index(i));
    const bool moved = (f.x().col(Eigen::Index(i)) - s.state.v().col(Eigen::Index(i))).norm() > 0.0;
    if (y < 0.7 || y > 11.3) {
      outer_moved += moved;
    } else if (y > 3.0 && y < 9.0) {
      ++inner;
      inner_moved += moved;
    }
  }
  BOOST_TEST(outer_moved == 0u);
  BOOST_TEST(inner_moved == inner);
}

// A sound wave in each equation of state, and its decay by both viscosities. A periodic strip of
// 64 x 8 particles (Lucy, h = 3, summation density) starts with v_x = A sin(k x), k = 2 pi / 64,
// A = 1e-3 c: the linear acoustic mode v_k(t) = A e^{-gamma t} cos(omega t). Its zero crossings
// give omega (damping does not move them) and its successive extrema, pi / omega apart, give
// gamma (damping moves every extremum by the same time). Predicted, by linearising the motion
// equation (Eq. 32b) about the lattice, displacements xi_j = xi e^{i k x_j}:
//   omega^2 = (c^2 - 2 p / rho) B^2 + (2 p / rho^2) m C,
//   B = (m / rho) sum_s sin(k s_x) dw/dx (s),  C = sum_s (1 - cos(k s_x)) d^2 w / dx^2 (s),
// the sums over one particle's lattice neighbours s, c^2 = dp/drho and p of the equation of state
// written out here (the ideal gas's adiabatic c^2 = gamma p / rho) at the lattice's summation
// density. In the continuum B -> -k W(k) and m C / rho -> k^2 W(k), W(k) = 1 - O(k^2 h^2), so that
// omega -> c k: the background pressure p enters through the lattice's error alone. On a square
// lattice that error drives a gas (p / rho c^2 = 1 / gamma) unstable (Lucy's kernel, h = 3: omega
// 16-18% below c k W(k), and growing modes, measured); the triangular lattice here has a small one.
// Damping: gamma = ((2 - 2/D) eta + zeta) k^2 / (2 rho), the longitudinal viscosity of both forms'
// continuum limit (viscosity.hpp), D = 2.
// Checked: with the pair viscosity, which damps every mode of the lattice, omega within 0.1% for
// every equation of state (measured 2e-4 at most; an equation of state whose c^2 is 1% off moves
// omega by 0.5%) and gamma within 2% (measured -0.8% to -1.0%: the lattice sums of the viscous
// terms differ from the continuum's by (k h)^2 terms, about 1% at k h = 0.29; a viscosity 5% off
// fails it). For the liquids, whose p / rho c^2 is small (0.15 and 0.09 here, against 1 / gamma
// for a gas), also without viscosity (omega, 0.1%) and with the tensor form (gamma within 3%,
// measured -2.2%). The sound speed the code itself uses, for its CFL check and the artificial
// viscosity (the signal rate c / h of particles at rest), is the written-out one to 1e-12. The gases without the pair form are
// not checked: the tensor form leaves the lattice's own modes undamped, and under the background
// pressure they grow into the measured mode (the ideal gas's omega then 1.3% off, its gamma 34%).
BOOST_AUTO_TEST_CASE(sound_waves_travel_at_the_equation_of_states_speed) {
  const int nx = 64, ny = 10;
  const double k = 2 * std::numbers::pi / nx, h = 3.0, height = ny * std::sqrt(3.0) / 2;
  struct Eos {
    std::string name, table;
    std::function<double(double rho, double e)> p, c2;  // written out: the pressure, dp/drho at fixed entropy
    bool thermal = false;
  };
  const std::vector<Eos> eos = {
      {"polytrope", "type = \"polytrope\"\nK = 0.5\ngamma = 2.0", [](double rho, double) { return 0.5 * rho * rho; },
       [](double rho, double) { return 2.0 * 0.5 * rho; }},
      {"polynomial", "type = \"polynomial\"\nrho0 = 0.9",
       [](double rho, double) { const double s = rho / 0.9; return s * s * s - s * s; },
       [](double rho, double) { const double s = rho / 0.9; return (3 * s * s - 2 * s) / 0.9; }},
      {"tait", "type = \"tait\"\nrho0 = 1.0\nc0 = 2.0\ngamma = 7.0", [](double rho, double) { return 4.0 / 7.0 * (std::pow(rho, 7.0) - 1.0); },
       [](double rho, double) { return 4.0 * std::pow(rho, 6.0); }},
      {"ideal_gas", "type = \"ideal_gas\"\ngamma = 1.4", [](double rho, double e) { return 0.4 * rho * e; },
       [](double, double e) { return 1.4 * 0.4 * e; }, true},
  };
  const sph::Lucy<2> w(h);
  for (const Eos& m : eos) {
    const bool liquid = m.name == "tait" || m.name == "polynomial";
    for (const std::string viscosity : {"", "tensor", "pair"}) {
      if (!liquid && viscosity != "pair") continue;
      BOOST_TEST_CONTEXT(m.name << (viscosity.empty() ? "" : ", " + viscosity + " viscosity")) {
        const double eta = viscosity.empty() ? 0.0 : 0.3, zeta = viscosity.empty() ? 0.0 : 0.1;
        std::string terms = "[[terms]]\ntype = \"spam\"\nh = 3.0\n[terms.eos]\n" + m.table + "\n";
        if (!viscosity.empty()) terms += fmt::format("[terms.viscosity]\nshear = {}\nbulk = {}\nform = \"{}\"\n", eta, zeta, viscosity);
        if (m.thermal) terms += "[[initial]]\ntype = \"field\"\nname = \"energy\"\nvalue = 1.0\n";
        Simulation<2> s = build<2>(fmt::format(R"(
[case]
name = "sound"
dimension = 2
[particles]
lattice = "triangular"
columns = {0}
rows = {1}
spacing = 1.0
[box]
periodic = [true, true]
lo = [0.0, 0.0]
hi = [{0}.0, {2}]
{3}
[integrator]
type = "leapfrog"
dt = 0.05
[[stages]]
name = "run"
duration = 1.0
thermo_interval = 1.0
)", nx, ny, height, terms));
        rates(s);  // builds the neighbour list
        double rho = 0.0;
        for (const auto& [name, values] : s.system.particle_arrays(0.0, s.state))
          if (name == "density") rho = values.front();
        const double mass = s.system.mass(), p = m.p(rho, 1.0), c2 = m.c2(rho, 1.0);
        BOOST_TEST(std::abs(s.system.signal_rate(0.0, s.state).first * h / std::sqrt(c2) - 1) < 1e-12);
        // B and C over particle 0's neighbours (every particle of the lattice sees the same).
        double B = 0.0, C = 0.0;
        const Vec<2> L(nx, height);
        for (std::size_t j = 1; j < s.state.particles(); ++j) {
          Vec<2> r = s.state.x().col(0) - s.state.x().col(Eigen::Index(j));
          for (int a = 0; a < 2; ++a) r[a] -= L[a] * std::round(r[a] / L[a]);
          const double q = r.norm();
          if (q >= h) continue;
          const double x2 = r[0] * r[0] / (q * q);
          B += mass / rho * std::sin(k * r[0]) * w.derivative(q) * r[0] / q;
          C += (1.0 - std::cos(k * r[0])) * (w.second_derivative(q) * x2 + w.derivative(q) * (1.0 - x2) / q);
        }
        const double omega = std::sqrt((c2 - 2 * p / rho) * B * B + 2 * p / (rho * rho) * mass * C);
        const double A = 1e-3 * std::sqrt(c2), gamma = ((2.0 - 2.0 / 2) * eta + zeta) * k * k / (2 * rho);
        for (std::size_t i = 0; i < s.state.particles(); ++i) s.state.v()(0, Eigen::Index(i)) = A * std::sin(k * s.state.x()(0, Eigen::Index(i)));
        const double dt = 0.05, periods = 3.0;
        const long steps = std::lround(periods * 2 * std::numbers::pi / omega / dt);
        std::vector<double> crossings, peak_t, peak_a;
        double last = A, best = 0.0, best_t = 0.0;
        s.integrator->start(s.system, s.state, 0.0, dt);
        for (long step = 0; step < steps; ++step) {
          if (const auto perm = s.system.begin_step(s.state); !perm.empty()) s.integrator->permute(perm);
          s.integrator->step(s.system, s.state, double(step) * dt, dt);
          const double t = double(step + 1) * dt;
          double a = 0.0;
          for (std::size_t i = 0; i < s.state.particles(); ++i) a += s.state.v()(0, Eigen::Index(i)) * std::sin(k * s.state.x()(0, Eigen::Index(i)));
          a *= 2.0 / double(s.state.particles());
          if ((a > 0) != (last > 0)) {
            crossings.push_back(t - dt * a / (a - last));
            if (crossings.size() > 1) {  // the extremum of the half-period just closed
              peak_t.push_back(best_t);
              peak_a.push_back(best);
            }
            best = 0.0;
          }
          if (std::abs(a) > best) {
            best = std::abs(a);
            best_t = t;
          }
          last = a;
        }
        BOOST_REQUIRE(crossings.size() >= 4u);
        const double measured_omega = std::numbers::pi * double(crossings.size() - 1) / (crossings.back() - crossings.front());
        const double measured_gamma = std::log(peak_a.front() / peak_a.back()) / (peak_t.back() - peak_t.front());
        BOOST_TEST_MESSAGE(fmt::format("{} {}: rho {:.5f}, p {:.4f}, c {:.5f}, c k {:.6f}; omega {:.6f} against {:.6f} ({:+.5f}); gamma {:.4e} against {:.4e} ({:+.4f})",
                                       m.name, viscosity, rho, p, std::sqrt(c2), std::sqrt(c2) * k, measured_omega, omega,
                                       measured_omega / omega - 1, measured_gamma, gamma, gamma > 0 ? measured_gamma / gamma - 1 : 0.0));
        BOOST_TEST(std::abs(measured_omega / omega - 1) < 1e-3);
        if (!viscosity.empty()) BOOST_TEST(std::abs(measured_gamma / gamma - 1) < (viscosity == "pair" ? 0.02 : 0.03));
      }
    }
  }
}

// Wall particles (boundary.hpp): a scrambled liquid with random continuity densities and
// velocities above four layers of wall particles, under gravity g. Each wall particle's pressure
// must be Adami et al.'s extrapolation, p_w = [sum_f p_f w_wf + g . sum_f rho_f (x_w - x_f) w_wf] /
// sum_f w_wf over its liquid neighbours f, summed here by brute force (1e-12 relative: the same
// sums in another order), and the wall particles get no rates (dv/dt, drho/dt zero, dx/dt = v).
// For a linear pressure p = p0 + rho g.(x - x0) of a uniform density the extrapolation is exact
// (the weighted mean of p_f plus g.rho (x_w - mean x_f) is p at x_w), which the hydrostatic tank
// tests in a scene (test_hydrostatic_tank).
BOOST_AUTO_TEST_CASE(wall_particles_take_the_extrapolated_pressure) {
  const double h = 3.0, gy = -0.2;
  Simulation<2> s = build<2>(fmt::format(R"(
[case]
name = "walls"
dimension = 2
[[particles]]
group = "walls"
spacing = 1.0
density = 1.0
region = {{ type = "box", lo = [0.0, -4.0], hi = [12.0, 0.0] }}
[[particles]]
group = "liquid"
spacing = 1.0
density = 1.0
region = {{ type = "box", lo = [0.0, 0.0], hi = [12.0, 8.0] }}
[box]
periodic = [true, false]
lo = [0.0, -4.0]
hi = [12.0, 12.0]
[[terms]]
type = "spam"
kernel = "wendland_c2"
h = {}
density = "continuity"
[terms.eos]
type = "tait"
rho0 = 1.0
c0 = 5.0
[terms.viscosity]
shear = 0.3
form = "pair"
[terms.boundary_particles]
groups = "walls"
[terms.gravity]
acceleration = [0.0, {}]
[[terms]]
type = "fixed"
groups = "walls"
[integrator]
type = "leapfrog"
dt = 0.01
[[stages]]
name = "run"
duration = 0.1
thermo_interval = 0.1
)", h, gy));
  const std::size_t walls = s.system.particles().group_index("walls");
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto rho = s.state.field(s.state.field_index("density"));
  for (std::size_t i = 0; i < s.state.particles(); ++i) {
    if (s.system.particles().group[i] == walls) continue;
    s.state.x()(0, Eigen::Index(i)) += 0.2 * u(rng);
    s.state.x()(1, Eigen::Index(i)) += 0.2 * u(rng);
    s.state.v().col(Eigen::Index(i)) = 0.3 * Vec<2>(u(rng), u(rng));
    rho[i] = 1.0 + 0.02 * u(rng);
  }
  const State<2> f = rates(s);
  std::vector<double> p;
  for (auto& [name, values] : s.system.particle_arrays(0.0, s.state))
    if (name == "pressure") p = std::move(values);
  const sph::WendlandC2<2> w(h);
  const auto tait = [](double r) { return 25.0 / 7.0 * (std::pow(r, 7.0) - 1.0); };
  double worst = 0.0, largest = 0.0, rates_left = 0.0;
  std::size_t acting = 0;
  for (std::size_t b = 0; b < s.state.particles(); ++b) {
    if (s.system.particles().group[b] != walls) continue;
    double sw = 0.0, sp = 0.0, sr = 0.0;
    for (std::size_t j = 0; j < s.state.particles(); ++j) {
      if (s.system.particles().group[j] == walls) continue;
      Vec<2> r = s.state.x().col(Eigen::Index(b)) - s.state.x().col(Eigen::Index(j));
      r[0] -= 12.0 * std::round(r[0] / 12.0);
      const double wbj = w.value(r.norm());
      sw += wbj;
      sp += tait(rho[j]) * wbj;
      sr += rho[j] * r[1] * wbj;
    }
    const double expected = sw > 0.0 ? (sp + gy * sr) / sw : 0.0;
    acting += sw > 0.0;
    worst = std::max(worst, std::abs(p[b] - expected));
    largest = std::max(largest, std::abs(expected));
    rates_left = std::max({rates_left, f.v().col(Eigen::Index(b)).norm(), std::abs(f.field(f.field_index("density"))[b]),
                           (f.x().col(Eigen::Index(b)) - s.state.v().col(Eigen::Index(b))).norm()});
  }
  BOOST_TEST_MESSAGE("wall particles with liquid neighbours: " << acting << "; largest extrapolated pressure " << largest);
  BOOST_TEST(acting > 24u);  // the two upper layers of 12, and some of the third, 3 below the lowest liquid row
  BOOST_TEST(worst < 1e-12 * largest);
  BOOST_TEST(rates_left == 0.0);
}

// Tait's powers (rho / rho0)^gamma and ^(gamma - 1) by repeated squaring for whole exponents
// (Tait::power): within 2e-15 of std::pow from 1 to 16 over compression and tension. Squaring
// takes at most 4 squarings and 4 products for n <= 16, each rounded by half an ulp: 4 ulp of
// 2.2e-16 at most, so 2e-15 leaves a factor of 2; a wrong exponent would be off by the ratio
// itself (7% and more here). A fractional exponent takes std::pow unchanged.
BOOST_AUTO_TEST_CASE(taits_whole_powers_are_stds) {
  for (int n = 1; n <= 16; ++n)
    for (double x = 0.7; x < 1.6; x += 0.013)
      BOOST_TEST(std::abs(materials::Tait::power(x, n) / std::pow(x, n) - 1.0) < 2e-15, "x = " << x << ", n = " << n);
  BOOST_TEST(materials::Tait::power(1.07, 7.5) == std::pow(1.07, 7.5));
  const materials::Tait tait{1.2, 5.0, 7.0};
  BOOST_TEST(tait.pressure(1.3) == tait.B() * (std::pow(1.3 / 1.2, 7.0) - 1.0), boost::test_tools::tolerance(1e-14));
  BOOST_TEST(tait.sound_speed2(1.3) == 25.0 * std::pow(1.3 / 1.2, 6.0), boost::test_tools::tolerance(2e-15));
}

// The liquids' inverse equations of state (EquationOfState::density_at, which gives wall particles
// their density): rho(p(rho)) = rho to 1e-12 over compression and tension, on the branch where
// dP/drho >= 0 for the polynomial (rho >= 2 rho0 / 3; below its least pressure, -4/27, it gives
// 2 rho0 / 3), and the Tait liquid's floor beyond -B.
BOOST_AUTO_TEST_CASE(liquids_invert_their_equations_of_state) {
  const materials::EquationOfState tait{materials::Tait{1.2, 5.0, 7.0}}, polynomial{materials::Polynomial{0.9}};
  for (double rho = 0.7; rho < 1.6; rho += 0.01) {
    BOOST_TEST(std::abs(tait.density_at(tait.pressure(rho, 0.0)) / rho - 1) < 1e-12);
    if (rho >= 2 * 0.9 / 3) BOOST_TEST(std::abs(polynomial.density_at(polynomial.pressure(rho, 0.0)) / rho - 1) < 1e-12);
  }
  BOOST_TEST(polynomial.density_at(-1.0) == 0.6);
  const double B = 1.2 * 25.0 / 7.0;
  BOOST_TEST(tait.density_at(-2 * B) == 1.2 * std::pow(1e-6, 1.0 / 7.0));
}

// The pressure-only loop's CFL estimate (detail::fastest_signal, after every step) takes the sound
// speeds from the pressures (sound_speed2_at: gamma P / rho, gamma (P + B) / rho) instead of the
// powers of sound_speed2: for every equation of state, over compression, tension (where the
// polynomial's c^2 is 0) and random velocities, both paths give max_i c_i + |v_i| within 1e-14
// of the direct form (a few roundings of 1.1e-16 each; a wrong gamma or B is off by percent).
BOOST_AUTO_TEST_CASE(the_cfl_estimate_from_the_pressures_is_the_sound_speeds) {
  using materials::EquationOfState;
  const std::vector<EquationOfState> models{EquationOfState{materials::Polytrope{0.5, 2.0}}, EquationOfState{materials::Polytrope{1.3, 1.4}},
                                            EquationOfState{materials::Tait{1.2, 5.0, 7.0}}, EquationOfState{materials::Polynomial{0.9}},
                                            EquationOfState{materials::IdealGas{5.0 / 3.0}}};
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> density(0.5, 1.7), speed(-3.0, 3.0), energy(0.0, 2.0);
  const std::size_t n = 103;  // not a multiple of 4: the vector path's tail too
  const bool had_avx2 = simd::avx2();
  for (const auto& eos : models) {
    std::vector<double> rho(n), p(n), v(3 * n);
    double direct = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      rho[i] = density(gen);
      const double e = energy(gen);
      p[i] = eos.pressure(rho[i], e) / (rho[i] * rho[i]);
      for (int k = 0; k < 3; ++k) v[3 * i + std::size_t(k)] = speed(gen);
      direct = std::max(direct, std::sqrt(eos.sound_speed2(rho[i], e)) + Eigen::Map<const Vec<3>>(v.data() + 3 * i).norm());
    }
    for (const bool on_vector : {false, true}) {
      simd::avx2() = on_vector && had_avx2;
      const double estimate = std::visit([&](const auto& m) { return sph::detail::fastest_signal<3>(m, rho.data(), p.data(), v.data(), 0, n); }, eos.model());
      BOOST_TEST(std::abs(estimate / direct - 1.0) < 1e-14, "vector path " << on_vector << ": " << estimate << " against " << direct);
    }
    simd::avx2() = had_avx2;
  }
}
