// Output files: VTK frames round-trip through VTK's own XML reader; thermo.csv, run.json and the
// .pvd collection are complete and no temporary file is left behind.
#define BOOST_TEST_MODULE output
#include <boost/test/unit_test.hpp>

#include <filesystem>
#include <fstream>
#include <random>

#include <fmt/format.h>

#include "spam/app/case_loader.hpp"
#include "spam/app/output.hpp"
#include "spam/app/run_case.hpp"
#include "support.hpp"

using namespace spam;
namespace fs = std::filesystem;


// A frame with random values survives write + read bit for bit (binary, not ASCII).
BOOST_AUTO_TEST_CASE(vtp_round_trip_is_exact) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g;
  app::Frame f;
  f.time = 12.8;
  const std::size_t n = 50;
  app::PointArray v{"velocity", 3, {}}, rho{"density", 1, {}};
  for (std::size_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      f.points.push_back(g(rng));
      v.values.push_back(g(rng));
    }
    rho.values.push_back(g(rng));
    f.id.push_back(std::int64_t(1000 + i));
    f.group.push_back(std::int32_t(i % 3));
  }
  f.arrays = {v, rho};
  const fs::path dir = test::fresh_dir("spam-test-vtp");
  app::write_vtp(dir / "f.vtp", f);
  const std::string xml = test::read_file(dir / "f.vtp");
  BOOST_TEST(xml.find("vtkZLibDataCompressor") != std::string::npos);  // compressed
  BOOST_TEST(xml.find("format=\"ascii\"") == std::string::npos);       // binary

  const app::Frame back = app::read_vtp(dir / "f.vtp");
  BOOST_TEST(back.time == f.time);
  BOOST_TEST(back.points == f.points);
  BOOST_TEST(back.id == f.id);
  BOOST_TEST(back.group == f.group);
  BOOST_REQUIRE(back.arrays.size() == 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    BOOST_TEST(back.arrays[k].name == f.arrays[k].name);
    BOOST_TEST(back.arrays[k].components == f.arrays[k].components);
    BOOST_TEST(back.arrays[k].values == f.arrays[k].values);
  }
}

// spam-run's outputs for the harmonic chain: the last frame holds the final state of the same
// run done in process, and every file is complete.
BOOST_AUTO_TEST_CASE(run_outputs_are_complete_and_match_the_state) {
  const fs::path out = test::fresh_dir("spam-test-run");
  const std::vector<std::string> sets{"integrator.dt=0.04"};
  const auto file = app::case_file(std::string(SPAM_SOURCE_DIR) + "/cases/harmonic-chain");
  app::RunOptions o;
  o.out = out;
  o.quiet = true;
  BOOST_REQUIRE(app::run_case(app::load_case(file, sets), o) == "completed");

  Simulation<1> sim = app::build_simulation<1>(app::load_case(file, sets).root());
  Observer<1> none;
  run(sim, none);

  // 102.4 / 12.8 = 8 frames after the initial one.
  const std::string pvd = test::read_file(out / "particles.pvd");
  for (int k = 0; k <= 8; ++k) {
    const std::string name = fmt::format("frames/particles_{:06d}.vtp", k);
    BOOST_TEST(pvd.find(name) != std::string::npos);
    BOOST_TEST(fs::exists(out / name));
  }
  const app::Frame last = app::read_vtp(out / "frames/particles_000008.vtp");
  BOOST_TEST(last.time == 102.4, boost::test_tools::tolerance(1e-12));
  BOOST_REQUIRE(last.id.size() == 8u);
  for (std::size_t i = 0; i < 8; ++i) {
    BOOST_TEST(last.points[3 * i] == sim.state.x()(0, Eigen::Index(i)));  // bitwise: same code, same order
    BOOST_TEST(last.arrays[0].values[3 * i] == sim.state.v()(0, Eigen::Index(i)));
    BOOST_TEST(last.id[i] == std::int64_t(i));
    BOOST_TEST(last.group[i] == (i == 0 ? 0 : i == 7 ? 2 : 1));  // first, interior, last
  }

  const std::string thermo = test::read_file(out / "thermo.csv");
  BOOST_TEST(thermo.rfind("step,time,kinetic_energy,potential_energy,total_energy\n", 0) == 0u);
  BOOST_TEST(std::count(thermo.begin(), thermo.end(), '\n') == 1 + 81);  // header + t = 0, 1.28, ..., 102.4

  const std::string json = test::read_file(out / "run.json");
  for (const char* key : {"\"case\": \"harmonic-chain\"", "\"particles\": 8", "\"steps\": 2560", "\"wall_seconds\"", "\"exit\": \"completed\""})
    BOOST_TEST(json.find(key) != std::string::npos, key);

  for (const auto& e : fs::recursive_directory_iterator(out))
    BOOST_TEST(e.path().filename().string().find(".tmp") == std::string::npos, e.path());
}

BOOST_AUTO_TEST_CASE(json_strings_are_escaped) {
  BOOST_TEST(app::json_escape("a\"b\\c\nd") == "\"a\\\"b\\\\c\\nd\"");
}

// A second run into a run's directory (the same case, or another with --force) first removes the
// earlier run's frames: a shorter run leaves none of the longer one's later frames, and the .pvd
// lists exactly the frames the directory holds.
BOOST_AUTO_TEST_CASE(a_shorter_run_leaves_no_stale_frames) {
  const fs::path out = test::fresh_dir("spam-test-stale");
  const auto file = app::case_file(std::string(SPAM_SOURCE_DIR) + "/cases/harmonic-chain");
  app::RunOptions o;
  o.out = out;
  o.quiet = true;
  BOOST_REQUIRE(app::run_case(app::load_case(file, {"integrator.dt=0.04"}), o) == "completed");
  BOOST_REQUIRE(fs::exists(out / "frames/particles_000008.vtp"));
  BOOST_REQUIRE(app::run_case(app::load_case(file, {"integrator.dt=0.04", "stages.0.duration=25.6"}), o) == "completed");
  const std::string pvd = test::read_file(out / "particles.pvd");
  std::size_t frames = 0;
  for (const auto& e : fs::directory_iterator(out / "frames")) {
    ++frames;
    BOOST_TEST(pvd.find("frames/" + e.path().filename().string()) != std::string::npos, e.path());
  }
  BOOST_TEST(frames == 3u);  // t = 0, 12.8, 25.6
  // A directory spam-run did not make keeps what it held, even with --force.
  const fs::path foreign = test::fresh_dir("spam-test-foreign");
  fs::create_directories(foreign / "frames");
  std::ofstream(foreign / "frames/notes.txt") << "mine";
  o.out = foreign;
  o.force = true;
  BOOST_REQUIRE(app::run_case(app::load_case(file, {"integrator.dt=0.04", "stages.0.duration=25.6"}), o) == "completed");
  BOOST_TEST(fs::exists(foreign / "frames/notes.txt"));
}
