// spam-run: runs a case directory (or case.toml) and writes particles.pvd, thermo.csv, run.json.
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <omp.h>
#include <unistd.h>

#include "spam/app/case_loader.hpp"
#include "spam/app/output.hpp"
#include "spam/app/run_case.hpp"
#include "spam/core/archive.hpp"

namespace {
// Set by SIGINT or SIGTERM: the run finishes its step, writes its outputs and stops.
volatile std::sig_atomic_t interrupt_requested = 0;
extern "C" void request_interrupt(int) { interrupt_requested = 1; }
// The exit status for a run's exit reason: 0 if it completed, 1 if it stopped.
int finish(const std::string& exit) {
  if (exit == "completed") return 0;
  fmt::print(stderr, "spam-run: stopped: {} (see run.json for the hint)\n", exit);
  return 1;
}
}  // namespace

int main(int argc, char** argv) {
  // OpenMP threads wait for work by sleeping, not spinning, unless OMP_WAIT_POLICY says
  // otherwise: on a machine shared with other work, spinning threads that outnumber the free
  // cores slow every parallel region to the scheduler's time slice (a two-thread run beside two
  // busy cores took 4x as long as one thread; sleeping, 1.4x), and unloaded runs lose nothing
  // measurable. libgomp reads the variable when it loads, before main, so it is set and the
  // program started again.
  if (!std::getenv("OMP_WAIT_POLICY") && ::setenv("OMP_WAIT_POLICY", "PASSIVE", 1) == 0) ::execv("/proc/self/exe", argv);
  std::signal(SIGINT, request_interrupt);
  std::signal(SIGTERM, request_interrupt);
  CLI::App cli{"spam-run: smooth-particle (SPAM) and molecular-dynamics scenes from a case file"};
  std::string case_path;
  std::string out;
  std::vector<std::string> sets;
  int threads = 0;
  bool check = false;
  bool quiet = false;
  std::string restart;
  auto* case_option = cli.add_option("case", case_path, "case directory (holding case.toml) or a .toml file");
  auto* restart_option = cli.add_option("--restart", restart, "go on with the run in this output directory from its checkpoint")
                             ->type_name("OUT");
  restart_option->excludes(case_option);
  cli.add_option("-o,--out", out, "output directory (default out/<case name>)");
  cli.add_option("--set", sets, "override a case key: dotted.key=value (repeatable)")->type_name("KEY=VALUE");
  cli.add_option("--threads", threads, "OpenMP threads (default: OMP_NUM_THREADS or all cores)")->check(CLI::PositiveNumber);
  cli.add_flag("--check", check, "validate the case and exit");
  cli.add_flag("-q,--quiet", quiet, "no progress line and no summary");
  double checkpoint_minutes = -1.0;
  cli.add_option("--checkpoint-minutes", checkpoint_minutes,
                 "wall-clock minutes between checkpoints (default: the case's [checkpoint] wall_minutes, else 15; 0: none)")
      ->check(CLI::NonNegativeNumber);
  bool force = false;
  cli.add_flag("--force", force, "write into an output directory spam-run did not make, or that holds another case's output");
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help prints and exits 0; a bad option is a usage error, exit status 2 as for a bad case.
    return cli.exit(e) == 0 ? 0 : 2;
  }

  if (threads > 0) omp_set_num_threads(threads);
  if (restart.empty() && case_path.empty()) {
    fmt::print(stderr, "spam-run: give a case to run, or --restart OUT\n{}", cli.help());
    return 2;
  }
  if (!restart.empty() && (!out.empty() || !sets.empty() || check || force)) {
    fmt::print(stderr, "spam-run: --restart goes on with the case and overrides kept in the checkpoint; it takes no -o, --set, --check or --force\n");
    return 2;
  }
  spam::app::RunOptions options;
  options.progress = !quiet && ::isatty(STDERR_FILENO);
  options.quiet = quiet;
  options.force = force;
  if (checkpoint_minutes >= 0.0) options.checkpoint_minutes = checkpoint_minutes;
  options.interrupt = &interrupt_requested;
  try {
    if (!restart.empty()) return finish(spam::app::restart_case(restart, options));
    const auto file = spam::app::case_file(case_path);
    const spam::CaseDocument doc = spam::app::load_case(file, sets);
    if (check) {
      spam::app::check_case(doc);
      if (!quiet) fmt::print("{}: ok\n", file.string());
      return 0;
    }
    const auto info = spam::app::read_case_info(doc.root());
    options.out = out.empty() ? std::filesystem::path("out") / info.name : std::filesystem::path(out);
    return finish(spam::app::run_case(doc, options));
  } catch (const spam::CheckpointError& e) {
    fmt::print(stderr, "spam-run: {}\n", e.what());
    return 2;
  } catch (const spam::ConfigError& e) {
    fmt::print(stderr, "spam-run: {}\n", e.what());
    return 2;
  } catch (const spam::app::OutputError& e) {
    fmt::print(stderr, "spam-run: stopped: {}; the files written before it are whole, and spam-run --restart goes on from the last checkpoint\n", e.what());
    return 3;
  } catch (const std::exception& e) {
    fmt::print(stderr, "spam-run: error: {}\n", e.what());
    return 3;
  }
}
