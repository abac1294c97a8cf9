// cases/free-expansion-spam (Sec. VIII, Eq. 33, Fig. 10) at reduced size (N = 1024):
// - with P = rho^2/2, m = 1 and Lucy's kernel the SPAM pipeline gives the accelerations of the
//   MD pipeline (cases/free-expansion-md, the Lucy pair potential) on the same configuration, to
//   round-off;
// - without XSPH the streams from neighbouring periodic images interpenetrate (Fig. 10a); with
//   Monaghan's velocity (Eq. 34) they stay apart (Fig. 10b).
#define BOOST_TEST_MODULE free_expansion_spam
#include <boost/test/unit_test.hpp>

#include <random>

#include "spam/app/case_loader.hpp"

using namespace spam;

namespace {

const std::vector<std::string> kReduced{"particles.columns=32", "particles.rows=32", "box.hi=[32.0, 32.0]"};

Simulation<2> reduced(const std::string& file, std::vector<std::string> extra = {}) {
  std::vector<std::string> o = kReduced;
  o.insert(o.end(), extra.begin(), extra.end());
  return app::build_simulation<2>(app::load_case(std::string(SPAM_SOURCE_DIR) + "/cases/" + file, o).root());
}

struct Rows : Observer<2> {
  void thermo(const ThermoRow& r) override { rows.push_back(r); }
  std::vector<ThermoRow> rows;
};

}  // namespace

BOOST_AUTO_TEST_CASE(spam_accelerations_are_md_accelerations) {
  Simulation<2> md = reduced("free-expansion-md/case.toml", {"fields.cells=[32,32]", "diagnostics.0.cells=[16,16]"});
  Simulation<2> sp = reduced("free-expansion-spam/case.toml");
  // The same configuration off the lattice (a lattice's forces nearly cancel).
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  for (Eigen::Index k = 0; k < md.state.x().size(); ++k) md.state.x().data()[k] += u(rng);
  sp.state.x() = md.state.x();
  State<2> a(md.state.particles(), md.state.layout()), b(sp.state.particles(), sp.state.layout());
  md.system.rates(0.0, md.state, a);
  sp.system.rates(0.0, sp.state, b);
  const double scale = a.v().cwiseAbs().maxCoeff(), diff = (a.v() - b.v()).cwiseAbs().maxCoeff();
  BOOST_TEST_MESSAGE("largest acceleration " << scale << ", largest MD - SPAM difference " << diff);
  // Both add (1/2 + 1/2) w' against w' over the same pairs in the same order: round-off only.
  BOOST_TEST(diff <= 1e-13 * scale);
}

BOOST_AUTO_TEST_CASE(xsph_keeps_the_streams_apart, *boost::unit_test::label("long")) {
  const std::vector<std::string> o{"diagnostics.0.centre=[8.0, 8.0]", "stages.0.duration=16", "stages.0.frame_interval=16"};
  double mixing[2];
  int k = 0;
  for (const std::string file : {"free-expansion-spam/case.toml", "free-expansion-spam/xsph.toml"}) {
    Simulation<2> s = reduced(file, o);
    Rows r;
    BOOST_REQUIRE(run(s, r).exit == "completed");
    mixing[k++] = r.rows.back().extra.at(0);
    // Momentum is conserved with and without XSPH (Eq. 35): the gas started at rest.
    BOOST_TEST(s.state.v().rowwise().sum().norm() < 1e-10);
  }
  BOOST_TEST_MESSAGE("mixing fraction at t = 16: " << mixing[0] << " without XSPH, " << mixing[1] << " with");
  // Measured 0.75 and 0.00: by t = 16 (the streams met at t ~ 2, the escape speed 2c/(gamma - 1)
  // = 4 from the edge to the midline 8 away) most plain SPAM particles have crossed into their
  // neighbours' territory, while XSPH holds the midlines.
  BOOST_TEST(mixing[0] > 0.5);
  BOOST_TEST(mixing[1] < 0.05);
}
