// Output files: VTK frames round-trip through VTK's own XML reader; thermo.csv, run.json and the
// .pvd collection are complete and no temporary file is left behind.
#define BOOST_TEST_MODULE output
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numeric>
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

// [output] lammps_data writes the last state as a LAMMPS data file that reads back as the same
// particles: two sets of different masses streaming across the periodic x faces and falling
// under gravity onto a reflecting floor (open in y). Read back as a case's particle file, the
// positions (wrapped into the box on x), velocities, masses and groups are those of the last
// frame, to the 17 digits written (exact but for the wrap's one subtraction: 1e-15 of the box).
BOOST_AUTO_TEST_CASE(lammps_data_output_reads_back_as_the_last_state) {
  const fs::path dir = test::fresh_dir("spam-test-lammps-data");
  const auto write = [&](const std::string& file, const std::string& text) {
    std::ofstream(dir / file) << text;
    return dir / file;
  };
  const fs::path a = write("a.toml", R"([case]
name = "stream"
dimension = 2
[[particles]]
group = "light"
mass = 0.5
spacing = 1.0
velocity = [1.3, 0.2]
region = { type = "box", lo = [0.0, 2.0], hi = [8.0, 4.0] }
[[particles]]
group = "heavy"
mass = 2.0
spacing = 1.0
velocity = [-0.7, 0.0]
region = { type = "box", lo = [0.0, 5.0], hi = [8.0, 7.0] }
[box]
periodic = [true, false]
lo = [0.0, 0.0]
hi = [8.0, 10.0]
[[terms]]
type = "gravity"
acceleration = [0.0, -0.5]
[[operations]]
type = "reflect"
axis = 1
position = 0.0
side = "lower"
[integrator]
type = "rk4"
dt = 0.01
[[stages]]
name = "run"
duration = 7.3
thermo_interval = 7.3
[output]
lammps_data = true
)");
  app::RunOptions o;
  o.out = dir / "a";
  o.quiet = true;
  BOOST_REQUIRE(app::run_case(app::load_case(a, {}), o) == "completed");
  const std::string data = test::read_file(o.out / "final.data");
  BOOST_TEST(data.find("32 atoms\n2 atom types\n") != std::string::npos);
  BOOST_TEST(data.find("1 0.5 # light\n2 2 # heavy\n") != std::string::npos);
  const app::Frame last = app::read_vtp(o.out / "frames/particles_000001.vtp");

  const fs::path b = write("b.toml", R"([case]
name = "back"
dimension = 2
[[particles]]
file = "a/final.data"
types = ["light", "heavy"]
[box]
periodic = [true, false]
lo = [0.0, 0.0]
hi = [8.0, 10.0]
[[terms]]
type = "gravity"
acceleration = [0.0, -0.5]
[integrator]
type = "rk4"
dt = 0.01
[[stages]]
name = "run"
duration = 0.01
thermo_interval = 0.01
)");
  const Simulation<2> back = app::build_simulation<2>(app::load_case(b, {}).root());
  BOOST_REQUIRE(back.state.particles() == last.id.size());
  std::vector<std::size_t> order(last.id.size());  // the frame's rows in id order, as the file's
  std::iota(order.begin(), order.end(), std::size_t(0));
  std::sort(order.begin(), order.end(), [&](std::size_t p, std::size_t q) { return last.id[p] < last.id[q]; });
  double worst = 0.0, left_box = 0.0;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const std::size_t i = order[k];
    const double x = last.points[3 * i] - 8.0 * std::floor(last.points[3 * i] / 8.0);
    left_box = std::max(left_box, std::abs(last.points[3 * i] - x));
    worst = std::max({worst, std::abs(back.state.x()(0, Eigen::Index(k)) - x), std::abs(back.state.x()(1, Eigen::Index(k)) - last.points[3 * i + 1])});
    BOOST_TEST(back.state.v()(0, Eigen::Index(k)) == last.arrays[0].values[3 * i]);
    BOOST_TEST(back.state.v()(1, Eigen::Index(k)) == last.arrays[0].values[3 * i + 1]);
    const std::string group = last.group_names[std::size_t(last.group[i])];
    BOOST_TEST(back.system.particles().group_names[std::size_t(back.system.particles().group[k])] == group);
    BOOST_TEST(back.system.mass(k) == (group == "light" ? 0.5 : 2.0));
  }
  BOOST_TEST(left_box > 1.0);  // particles did cross the periodic faces
  BOOST_TEST(worst < 1e-14);
}

// [output] frames = false writes no particle frames and no collection; arrays chooses the
// frames' arrays, in its order; an array the frames lack stops the run at its first frame, with
// the key's place, the arrays the run has, and run.json saying so.
BOOST_AUTO_TEST_CASE(output_choices_limit_the_frames) {
  const auto file = app::case_file(std::string(SPAM_SOURCE_DIR) + "/cases/harmonic-chain");
  const auto run_with = [&](const std::string& name, std::vector<std::string> sets) {
    app::RunOptions o;
    o.out = test::fresh_dir(name) / "run";
    o.quiet = true;
    sets.push_back("stages.0.duration=12.8");
    return std::make_pair(o.out, app::run_case(app::load_case(file, sets), o));
  };
  const auto [none, done] = run_with("spam-test-no-frames", {"output.frames=false"});
  BOOST_TEST(done == "completed");
  BOOST_TEST(!fs::exists(none / "particles.pvd"));
  BOOST_TEST(fs::is_empty(none / "frames"));
  BOOST_TEST(fs::exists(none / "thermo.csv"));

  // A SPAM run's frames hold velocity, density and pressure: two of them, in the case's order.
  app::RunOptions o;
  o.out = test::fresh_dir("spam-test-some-arrays") / "run";
  o.quiet = true;
  BOOST_TEST(app::run_case(app::load_case(fs::path(SPAM_SOURCE_DIR) / "cases/column-spam-equilibrium/small.toml",
                                          {"stages.0.duration=1", "output.arrays=[\"pressure\", \"velocity\"]"}),
                           o) == "completed");
  const app::Frame f = app::read_vtp(o.out / "frames/particles_000001.vtp");
  BOOST_REQUIRE(f.arrays.size() == 2u);
  BOOST_TEST(f.arrays[0].name == "pressure");
  BOOST_TEST(f.arrays[1].name == "velocity");
  BOOST_TEST(f.id.size() == 500u);

  std::string message;
  o.out = test::fresh_dir("spam-test-missing-array") / "run";
  try {
    app::run_case(app::load_case(file, {"output.arrays=[\"density\"]"}), o);
  } catch (const ConfigError& e) {
    message = e.what();
  }
  BOOST_TEST_MESSAGE(message);
  BOOST_TEST(message.find("output.arrays: the frames have no per-particle array \"density\"; this run's are velocity") != std::string::npos);
  BOOST_TEST(test::read_file(o.out / "run.json").find("\"exit\": \"bad input\"") != std::string::npos);
}

// formats = ["vtk", "xyz"]: each frame also as extended XYZ, the same particles and numbers as
// its .vtp (17 digits: exact), with the box as Lattice and Origin, pbc and the time.
BOOST_AUTO_TEST_CASE(extended_xyz_frames_hold_the_vtk_frames_numbers) {
  app::RunOptions o;
  o.out = test::fresh_dir("spam-test-xyz") / "run";
  o.quiet = true;
  BOOST_REQUIRE(app::run_case(app::load_case(fs::path(SPAM_SOURCE_DIR) / "cases/column-spam-equilibrium/small.toml",
                                             {"stages.0.duration=1", "output.formats=[\"vtk\", \"xyz\"]"}),
                              o) == "completed");
  const app::Frame f = app::read_vtp(o.out / "frames/particles_000001.vtp");
  std::istringstream in(test::read_file(o.out / "frames/particles_000001.xyz"));
  std::string line;
  std::getline(in, line);
  BOOST_TEST(line == "500");
  std::getline(in, line);
  BOOST_TEST_MESSAGE(line);
  BOOST_TEST(line.find("Lattice=\"8 0 0 0 60 0 0 0 1\" Origin=\"0 0 -0.5\" pbc=\"T F F\" Time=1 ") == 0u);  // 2D: a unit thickness
  BOOST_TEST(line.find("Properties=species:S:1:pos:R:3:id:I:1:velocity:R:3:density:R:1:pressure:R:1") != std::string::npos);
  double worst = 0.0;
  for (std::size_t i = 0; i < 500; ++i) {
    std::getline(in, line);
    std::istringstream row(line);
    std::string species;
    double x[3], v[3], rho, p;
    std::int64_t id;
    row >> species >> x[0] >> x[1] >> x[2] >> id >> v[0] >> v[1] >> v[2] >> rho >> p;
    BOOST_TEST(species == "bulk");
    BOOST_TEST(id == f.id[i]);
    for (int a = 0; a < 3; ++a) worst = std::max({worst, std::abs(x[a] - f.points[3 * i + std::size_t(a)]), std::abs(v[a] - f.arrays[0].values[3 * i + std::size_t(a)])});
    worst = std::max({worst, std::abs(rho - f.arrays[1].values[i]), std::abs(p - f.arrays[2].values[i])});
  }
  BOOST_TEST(worst == 0.0);
}
