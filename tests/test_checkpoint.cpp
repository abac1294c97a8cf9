// Checkpoint files: the CRC-32 is the standard one, the archive reads back what it wrote and
// refuses what it did not, and a real checkpoint is accepted whole but refused, with a
// CheckpointError and never a crash, after any truncation or any damaged byte. Exact restarts of
// whole runs are checked end to end by restart_test.sh.
#define BOOST_TEST_MODULE checkpoint
#include <boost/test/unit_test.hpp>

#include <cstring>
#include <map>

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <limits>

#include "spam/app/case_loader.hpp"
#include "spam/app/run_case.hpp"
#include "spam/core/archive.hpp"
#include "spam/core/checkpoint.hpp"
#include "support.hpp"

using namespace spam;
namespace fs = std::filesystem;

// The check value of CRC-32/ISO-HDLC (zlib's crc32) for the nine digits "123456789".
BOOST_AUTO_TEST_CASE(crc32_check_value) {
  BOOST_TEST(crc32("123456789") == 0xCBF43926u);
  BOOST_TEST(crc32("") == 0u);
}

BOOST_AUTO_TEST_CASE(archive_round_trip) {
  ArchiveWriter w;
  w.section("head");
  w.u64(42);
  w.i64(-7);
  w.f64(std::numeric_limits<double>::denorm_min());
  w.boolean(true);
  w.str("name with spaces");
  w.array(std::vector<double>{1.5, -0.0, 1e300});
  ArchiveReader r(w.bytes(), "test");
  r.section("head");
  BOOST_TEST(r.u64("a") == 42u);
  BOOST_TEST(r.i64("b") == -7);
  BOOST_TEST(r.f64("c") == std::numeric_limits<double>::denorm_min());
  BOOST_TEST(r.boolean("d"));
  BOOST_TEST(r.str("e") == "name with spaces");
  const auto v = r.array<double>("f", 3);
  BOOST_TEST(v[2] == 1e300);
  BOOST_TEST(std::signbit(v[1]));
  r.expect_end();
}

BOOST_AUTO_TEST_CASE(archive_refuses_what_it_did_not_write) {
  ArchiveWriter w;
  w.section("state");
  w.u64(std::uint64_t(1) << 60);  // a length far beyond the data: refused before allocating
  ArchiveReader wrong(w.bytes(), "test");
  BOOST_CHECK_THROW(wrong.section("system"), CheckpointError);
  ArchiveReader huge(w.bytes(), "test");
  huge.section("state");
  BOOST_CHECK_THROW(huge.array<double>("y"), CheckpointError);
  ArchiveReader count(w.bytes(), "test");
  count.section("state");
  BOOST_CHECK_THROW(count.count("items", 8), CheckpointError);
}

// A checkpoint of a real run (the harmonic chain with Gear, whose history is the largest part).
BOOST_AUTO_TEST_CASE(damaged_checkpoints_are_refused) {
  const auto [out, exit] = test::run_case("spam-test-checkpoint", "cases/harmonic-chain/case.toml",
                                          {"integrator.type=gear", "stages.0.duration=12.8"});
  BOOST_TEST(exit == "completed");
  const std::string good = test::read_file(out / "checkpoint.bin");
  BOOST_REQUIRE_NO_THROW(app::check_checkpoint(good, "good"));

  std::size_t refused = 0, tries = 0;
  for (std::size_t n = 0; n < good.size(); n += 7) {  // truncations
    ++tries;
    try {
      app::check_checkpoint(std::string_view(good).substr(0, n), "truncated");
    } catch (const CheckpointError&) {
      ++refused;
    }
  }
  for (std::size_t k = 0; k < good.size(); k += 5) {  // one damaged byte anywhere
    std::string bad = good;
    bad[k] = char(bad[k] ^ 0x10);
    ++tries;
    try {
      app::check_checkpoint(bad, "damaged");
    } catch (const CheckpointError&) {
      ++refused;
    }
  }
  // A CRC-32 detects every error burst of up to 32 bits, so every one must be refused.
  BOOST_TEST(refused == tries);
}

// A checkpoint of another format version (an older spam-run's), its frame otherwise whole (the
// right length and CRC): refused with a message naming both versions, before any of it is read.
BOOST_AUTO_TEST_CASE(a_checkpoint_of_another_format_version_is_refused) {
  std::string old = frame_checkpoint("payload of a version-1 checkpoint");
  const std::uint32_t v1 = kCheckpointVersion - 1;
  std::memcpy(old.data() + kCheckpointMagic.size(), &v1, 4);
  std::string message;
  try {
    unframe_checkpoint(old, "old.bin");
  } catch (const CheckpointError& e) {
    message = e.what();
  }
  BOOST_TEST(message.find(fmt::format("checkpoint format version {}", v1)) != std::string::npos, message);
  BOOST_TEST(message.find(fmt::format("this spam-run reads version {}", kCheckpointVersion)) != std::string::npos, message);
  BOOST_TEST(message.rfind("old.bin: ", 0) == 0u, message);
}

// Every input that ever crashed the checkpoint fuzzer (tests/fuzz/regressions/*.bin) is read as
// a file and as a framed payload. As a file each is refused (a payload, not a framed checkpoint);
// framed, each is handled as recorded here: refused with a CheckpointError or a ConfigError
// holding the recorded words, or accepted (an empty record). A new input needs its record.
BOOST_AUTO_TEST_CASE(fuzz_regressions) {
  // Both were found against an older layout; framed, they are now (format 3, whose run section
  // holds the adaptive step after the time) refused as truncated in a section name (byte 2492),
  // before the code they once crashed.
  const std::map<std::string, std::string> framed_outcome = {
      {"far-neighbour-reference.bin", "truncated inside section name"},
      {"far-reference-timeout.bin", "truncated inside section name"},
  };
  std::size_t n = 0;
  for (const auto& f : fs::directory_iterator(fs::path(SPAM_SOURCE_DIR) / "tests/fuzz/regressions")) {
    if (f.path().extension() != ".bin") continue;
    const std::string name = f.path().filename().string(), bytes = test::read_file(f.path());
    const auto outcome = [&](const std::string& input) {
      try {
        app::check_checkpoint(input, name);
      } catch (const CheckpointError& e) {
        return std::string(e.what());
      } catch (const ConfigError& e) {
        return std::string(e.what());
      }
      return std::string();
    };
    BOOST_TEST_CONTEXT(name) {
      BOOST_TEST(outcome(bytes).find("not a spam checkpoint") != std::string::npos);
      const auto expected = framed_outcome.find(name);
      BOOST_REQUIRE_MESSAGE(expected != framed_outcome.end(), "record the outcome of " << name << " in this test");
      const std::string got = outcome(frame_checkpoint(bytes));
      BOOST_TEST_MESSAGE(name << " framed: " << (got.empty() ? "accepted" : got));
      if (expected->second.empty())
        BOOST_TEST(got.empty(), got);
      else
        BOOST_TEST(got.find(expected->second) != std::string::npos, got);
    }
    ++n;
  }
  BOOST_TEST(n == framed_outcome.size());
}

// Verlet hands the displacement it measured in its second kick to the next step's rebuild
// decision (System::measured_displacement); a run restored from a checkpoint, which would
// otherwise measure for itself and estimate the coming step's growth, could rebuild a step
// sooner or later than the uninterrupted run. The measurement travels in the checkpoint: the
// restored run holds the same numbers, bit for bit, and goes on bit for bit with the original
// (rebuilds and re-sorts included: a different rebuild step would change the pair order, and so
// the round-off, at once).
BOOST_AUTO_TEST_CASE(a_restored_verlet_run_rebuilds_as_the_original) {
  const std::string text = R"(
[case]
name = "verlet-restart"
dimension = 2
[particles]
lattice = "triangular"
columns = 20
rows = 20
spacing = 1.0
bottom = 0.0
[box]
periodic = [true, true]
lo = [0.0, -0.4330127018922193]
hi = [20.0, 16.887495373796556]
[[terms]]
type = "pair"
potential = "hoover"
[[initial]]
type = "maxwell"
temperature = 0.5
seed = 3
[neighbour]
skin = 0.3
[integrator]
type = "verlet"
dt = 0.01
[[stages]]
name = "run"
duration = 10.0
thermo_interval = 10.0
)";
  const auto build = [&] { return app::build_simulation<2>(CaseDocument::parse(text, "verlet-restart.toml").root()); };
  const auto step = [](Simulation<2>& s, State<2>& before) {
    if (const auto perm = s.system.begin_step(s.state); !perm.empty()) s.integrator->permute(perm);
    BOOST_REQUIRE(s.integrator->advance(s.system, s.state, before, s.time, 0.01));
    s.time += 0.01;
    ++s.step;
  };
  Simulation<2> a = build();
  a.system.begin_step(a.state);
  a.integrator->start(a.system, a.state, 0.0, 0.01);
  State<2> before_a, before_b;
  for (int k = 0; k < 137; ++k) step(a, before_a);
  const auto pending = a.system.pending_displacement();
  BOOST_REQUIRE(pending);
  ArchiveWriter w;
  save(a, ResumePoint{}, w);
  Simulation<2> b = build();
  ArchiveReader r(w.bytes(), "verlet-restart");
  restore(b, r);
  const auto restored = b.system.pending_displacement();
  BOOST_REQUIRE(restored);
  BOOST_TEST(restored->now == pending->now);
  BOOST_TEST(restored->ahead == pending->ahead);
  const std::size_t builds = a.system.neighbours()->builds();
  for (int k = 0; k < 300; ++k) {
    step(a, before_a);
    step(b, before_b);
  }
  BOOST_TEST(a.system.neighbours()->builds() > builds + 10);  // the comparison spans many rebuilds
  BOOST_TEST(b.system.neighbours()->builds() == a.system.neighbours()->builds());
  BOOST_TEST(std::equal(a.state.data().begin(), a.state.data().end(), b.state.data().begin(), b.state.data().end()));
}
