// Unstable runs stop with the reason, the step, the particle and a hint, after writing the last
// good frame: non-finite values, an energy blow-up past the case's limit, a particle through a
// wall, and a time step above the omega_max dt stability estimate.
#define BOOST_TEST_MODULE stops
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <limits>

#include "spam/app/case_loader.hpp"
#include "spam/boundaries/walls.hpp"
#include "spam/core/integrators.hpp"

using namespace spam;

namespace {

// A free particle that turns the velocity of particle 1 into NaN after time `after`.
class Poison final : public Term<1> {
 public:
  explicit Poison(double after = 1.0) : after_(after) {}
  std::string_view name() const override { return "poison"; }
  void add_rates(const Context<1>& c, const State<1>&, State<1>& dydt) const override {
    if (c.time > after_) dydt.v()(0, 1) = std::numeric_limits<double>::quiet_NaN();
  }

 private:
  double after_;
};

// Anti-friction dv/dt = +v: energy grows like exp(2t).
class Pump final : public Term<1> {
 public:
  std::string_view name() const override { return "pump"; }
  TermTraits traits() const override { return {.velocity_dependent = true}; }
  void add_rates(const Context<1>&, const State<1>& y, State<1>& dydt) const override { dydt.v() += y.v(); }
};

struct Frames : Observer<1> {
  void frame(System<1>&, const State<1>& y, std::uint64_t step, double) override {
    last_x = y.x();
    last_v = y.v();
    steps.push_back(step);
  }
  Columns<1> last_x, last_v;
  std::vector<std::uint64_t> steps;
};

Simulation<1> three_particles(std::unique_ptr<Term<1>> term, double dt, std::uint64_t steps,
                              std::unique_ptr<Integrator<1>> method = std::make_unique<RungeKutta4<1>>()) {
  Particles p;
  p.group_names = {"all"};
  for (int i = 0; i < 3; ++i) {
    p.id.push_back(10 + i);  // ids differ from indices, to see that the report gives the id
    p.group.push_back(0);
  }
  Box<1> box;
  box.lo[0] = -10.0;
  box.hi[0] = 10.0;
  Simulation<1> sim(System<1>(box, p, 1.0, 0.3), std::move(method));
  sim.system.add(std::move(term));
  sim.state = State<1>(3, sim.system.layout());
  sim.state.x() << -1.0, 0.0, 1.0;
  sim.state.v() << 0.5, -0.5, 1.0;
  sim.stages.push_back({"run", dt, steps, 10, 0, {}});
  return sim;
}

}  // namespace

BOOST_AUTO_TEST_CASE(non_finite_values_stop_the_run_after_the_last_good_frame) {
  Simulation<1> sim = three_particles(std::make_unique<Poison>(), 0.1, 100);
  Frames f;
  const RunResult r = run(sim, f);
  BOOST_REQUIRE(r.stop);
  BOOST_TEST_MESSAGE(r.exit << "; hint: " << r.stop->hint);
  BOOST_TEST(r.stop->reason.find("non-finite") != std::string::npos);
  BOOST_TEST(r.stop->particle == 11);  // particle index 1, id 11
  BOOST_TEST(r.stop->step == 11u);     // step 11 (t = 1 -> 1.1) is the first whose RK4 stages pass t = 1
  BOOST_TEST(!r.stop->hint.empty());
  BOOST_TEST(std::isfinite(f.last_v(0, 1)));  // the frame written last is the good one
  BOOST_TEST(f.last_x(0, 2) == 1.0 + 1.0, boost::test_tools::tolerance(1e-12));  // the state at t = 1
}

// Verlet writes each step beside the state it started from and checks the new values in its
// second kick (Integrator::advance): the same stop, with the state before the step as its frame.
BOOST_AUTO_TEST_CASE(verlet_finds_non_finite_values_itself_and_keeps_the_state_before_the_step) {
  // The acceleration at the end of step 11 (t = 1.1) is the first taken after t = 1.05.
  Simulation<1> sim = three_particles(std::make_unique<Poison>(1.05), 0.1, 100, std::make_unique<VelocityVerlet<1>>());
  Frames f;
  const RunResult r = run(sim, f);
  BOOST_REQUIRE(r.stop);
  BOOST_TEST(r.stop->reason.find("non-finite") != std::string::npos);
  BOOST_TEST(r.stop->particle == 11);
  BOOST_TEST(r.stop->step == 11u);
  BOOST_TEST(std::isfinite(f.last_v(0, 1)));
  // Free particles: Verlet is exact, and the last good frame is the state at t = 1.
  BOOST_TEST(f.last_x(0, 2) == 1.0 + 1.0, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(f.last_x(0, 0) == -1.0 + 0.5, boost::test_tools::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(an_energy_blow_up_past_the_limit_stops_the_run) {
  Simulation<1> sim = three_particles(std::make_unique<Pump>(), 0.01, 1000);
  sim.limits.energy_growth = 1.0;  // |E - E0| > E0: the energy doubles at t = ln 2 / 2 = 0.35
  Frames f;
  const RunResult r = run(sim, f);
  BOOST_REQUIRE(r.stop);
  BOOST_TEST_MESSAGE(r.exit);
  BOOST_TEST(r.stop->reason.find("energy blow-up") != std::string::npos);
  // Thermo rows every 10 steps: the first row past t = 0.347 is at step 40.
  BOOST_TEST(r.stop->step == 40u);
}

BOOST_AUTO_TEST_CASE(a_particle_through_a_wall_stops_the_run) {
  // A soft wall at x = 2 that cannot stop particle 3 (velocity 1, k = 0.01): it passes 1 deep.
  Simulation<1> sim = three_particles(std::make_unique<boundaries::WallPotential<1>>(0, 2.0, boundaries::Side::upper, 0.01, 1.0), 0.01, 1000);
  Frames f;
  const RunResult r = run(sim, f);
  BOOST_REQUIRE(r.stop);
  BOOST_TEST_MESSAGE(r.exit);
  BOOST_TEST(r.stop->reason.find("inside the wall") != std::string::npos);
  BOOST_TEST(r.stop->particle == 12);
  BOOST_TEST(f.last_x(0, 2) <= 3.0);  // the last good frame still has it within the limit
  // When: it reaches the wall at t = 1 and, with U = k d^4 (unit mass, v0 = 1), depth d at
  // t = 1 + int_0^d (1 - 2 k s^4)^(-1/2) ds, so depth 1 at t = 2.0020169 (the quadrature
  // converged): step 200.2, and the first step past it is 201. RK4 at dt = 0.01 puts the
  // crossing within 1e-8 of that time, far inside the step, so a check one step late or early
  // fails here.
  BOOST_TEST(r.stop->step == 201u);
}

BOOST_AUTO_TEST_CASE(a_time_step_above_the_stability_estimate_stops_the_run) {
  // The harmonic chain's fastest mode has omega = 2 (Eq. 11 at k = pi): dt = 1.28 gives
  // omega dt = 2.56 > 2. It stops before the first step, with the largest stable dt as hint.
  const auto file = app::case_file(std::string(SPAM_SOURCE_DIR) + "/cases/harmonic-chain");
  Simulation<1> sim = app::build_simulation<1>(app::load_case(file, {"integrator.dt=1.28"}).root());
  Frames f;
  const RunResult r = run(sim, f);
  BOOST_REQUIRE(r.stop);
  BOOST_TEST_MESSAGE(r.exit << "; hint: " << r.stop->hint);
  BOOST_TEST(r.stop->reason.find("omega_max dt = 2.56") != std::string::npos);
  BOOST_TEST(r.stop->step == 0u);
  BOOST_TEST(r.stop->hint.find("dt <= 1") != std::string::npos);
  // Fig. 4's largest step, dt = 0.32 (omega dt = 0.64), runs.
  Simulation<1> fine = app::build_simulation<1>(app::load_case(file, {"integrator.dt=0.32"}).root());
  BOOST_TEST(run(fine, f).exit == "completed");
}

BOOST_AUTO_TEST_CASE(a_time_step_above_the_cfl_estimate_stops_a_spam_run) {
  // The free-expansion gas at density 4 has c = sqrt(gamma K rho) = 2 (P = rho^2/2), h = 3:
  // dt = 0.5 gives the Courant number dt c / h = 0.33 > 0.25, refused before the first step;
  // the case's dt = 0.05 (0.033) runs.
  const auto file = app::case_file(std::string(SPAM_SOURCE_DIR) + "/cases/free-expansion-spam");
  const std::vector<std::string> small{"particles.columns=16", "particles.rows=16", "box.hi=[16.0, 16.0]", "stages.0.duration=1"};
  std::vector<std::string> o = small;
  o.push_back("integrator.dt=0.5");
  Simulation<2> sim = app::build_simulation<2>(app::load_case(file, o).root());
  Observer<2> quiet;
  const RunResult r = run(sim, quiet);
  BOOST_REQUIRE(r.stop);
  BOOST_TEST_MESSAGE(r.exit << "; hint: " << r.stop->hint);
  BOOST_TEST(r.stop->reason.find("CFL") != std::string::npos);
  BOOST_TEST(r.stop->reason.find("= 0.3333") != std::string::npos);
  BOOST_TEST(r.stop->hint.find("dt <= 0.375") != std::string::npos);
  Simulation<2> fine = app::build_simulation<2>(app::load_case(file, small).root());
  BOOST_TEST(run(fine, quiet).exit == "completed");
}

BOOST_AUTO_TEST_CASE(a_spam_run_stops_at_the_first_step_past_the_cfl_estimate) {
  // The same gas (the pressure-only loop) at dt = 0.2: Courant 0.13 at rest; the expansion
  // (c + u = 4 - c in the rarefaction of this gamma = 2 gas, u + 2 c conserved) lifts the
  // fastest signal past 0.25 h / dt some forty steps on. With a thermo row every step the run
  // checks the state's own signal rate after each; with one row every 150 steps it must stop at
  // the same step, from the check after every step (the step's last evaluation: its RK4 stage
  // lies within the step, hence one step either way), not at the row.
  const auto file = app::case_file(std::string(SPAM_SOURCE_DIR) + "/cases/free-expansion-spam");
  const auto stop_step = [&](const std::string& thermo) {
    const std::vector<std::string> o{"particles.columns=16", "particles.rows=16", "box.hi=[16.0, 16.0]", "diagnostics.0.centre=[4.0, 4.0]",
                                     "integrator.dt=0.2", "stages.0.duration=30", "stages.0.frame_interval=30", "stages.0.thermo_interval=" + thermo};
    Simulation<2> sim = app::build_simulation<2>(app::load_case(file, o).root());
    Observer<2> quiet;
    const RunResult r = run(sim, quiet);
    BOOST_REQUIRE(r.stop);
    BOOST_TEST(r.stop->reason.find("CFL") != std::string::npos);
    BOOST_TEST_MESSAGE("thermo every " << thermo << ": stop at step " << r.stop->step << ": " << r.stop->reason);
    return double(r.stop->step);
  };
  const double every_step = stop_step("0.2"), rare = stop_step("30");
  BOOST_TEST(every_step > 10.0);  // past the start: the rise is the expansion's
  BOOST_TEST(std::abs(rare - every_step) <= 1.0);
}
