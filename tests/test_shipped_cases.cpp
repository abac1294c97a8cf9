// Every case file shipped in cases/ builds and takes its first steps: each stage is cut to a few
// steps and the run must complete (no stop: every value finite, no particle through a wall, the
// time step within its stability estimate) with every thermo row finite. In the release suite
// this catches a case file that no longer loads or that starts badly; in the sanitized suite it
// is what steps each scene's code (the long physics checks, labelled `long`, are left out there).
#define BOOST_TEST_MODULE shipped_cases
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <cmath>
#include <exception>
#include <filesystem>
#include <vector>

#include "spam/app/case_loader.hpp"

using namespace spam;

namespace {

// Steps per stage: each of the stage's force terms, boundaries and thermostats is evaluated several
// times (five RK4 steps are twenty rate evaluations); operations on a longer interval may not run.
constexpr std::uint64_t kSteps = 5;

// The .toml files of every scene directory; each directory must hold its case.toml.
std::vector<std::filesystem::path> case_files() {
  std::vector<std::filesystem::path> files;
  for (const auto& dir : std::filesystem::directory_iterator(std::string(SPAM_SOURCE_DIR) + "/cases"))
    if (dir.is_directory()) {
      BOOST_TEST(std::filesystem::exists(dir.path() / "case.toml"), dir.path().filename().string() << " has a case.toml");
      for (const auto& f : std::filesystem::directory_iterator(dir.path()))
        if (f.path().extension() == ".toml") files.push_back(f.path());
    }
  std::sort(files.begin(), files.end());
  return files;
}

template <int D>
struct Rows : Observer<D> {
  void thermo(const ThermoRow& r) override {
    finite = finite && std::isfinite(r.kinetic) && std::isfinite(r.potential) &&
             std::all_of(r.extra.begin(), r.extra.end(), [](double v) { return std::isfinite(v); });
    ++rows;
  }
  bool finite = true;
  std::size_t rows = 0;
};

template <int D>
void first_steps(const CaseDocument& doc) {
  Simulation<D> sim = app::build_simulation<D>(doc.root());
  std::uint64_t steps = 0;
  for (Stage& s : sim.stages) {
    s.steps = std::min(s.steps, kSteps);
    s.thermo_every = 1;
    s.frame_every = 0;
    steps += s.steps;
    // An adaptive stage ends at its duration: kSteps of its longest step, a row each (its steps
    // are as many or more, each at most dt).
    if (sim.adaptive) {
      s.duration = std::min(s.duration, double(kSteps) * s.dt);
      s.thermo_interval = s.frame_interval = s.dt;
      steps += kSteps;
    }
  }
  Rows<D> rows;
  const RunResult r = run(sim, rows);
  BOOST_TEST(r.exit == "completed");
  if (sim.adaptive)
    BOOST_TEST(r.steps >= steps);
  else
    BOOST_TEST(r.steps == steps);
  BOOST_TEST(rows.rows > std::size_t(0));
  BOOST_TEST(rows.finite);
}

}  // namespace

BOOST_AUTO_TEST_CASE(every_shipped_case_takes_its_first_steps) {
  const auto files = case_files();
  BOOST_TEST_MESSAGE(files.size() << " case files");
  // The exact number of case files in cases/ (26 directories, 50 files), so that a file lost
  // from the tree fails here; a case added updates it.
  BOOST_TEST(files.size() == std::size_t(50));
  for (const auto& f : files) {
    BOOST_TEST_CONTEXT(f.parent_path().filename().string() + "/" + f.filename().string()) {
      try {
        const CaseDocument doc = app::load_case(f, {});
        switch (app::read_case_info(doc.root()).dimension) {
          case 1: first_steps<1>(doc); break;
          case 2: first_steps<2>(doc); break;
          case 3: first_steps<3>(doc); break;
          default: BOOST_ERROR("dimension outside 1-3");
        }
      } catch (const std::exception& e) {  // the other files are still tried
        BOOST_ERROR(e.what());
      }
    }
  }
}
