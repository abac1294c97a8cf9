// spam-run: runs a case directory (or case.toml) and writes particles.pvd, thermo.csv, run.json.
#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <omp.h>
#include <unistd.h>

#include "spam/app/case_loader.hpp"
#include "spam/app/mpi.hpp"
#include "spam/app/output.hpp"
#include "spam/app/run_case.hpp"
#include "spam/core/archive.hpp"

namespace {
// Set by SIGINT or SIGTERM: the run finishes its step, writes its outputs and stops.
volatile std::sig_atomic_t interrupt_requested = 0;
extern "C" void request_interrupt(int) { interrupt_requested = 1; }
// The exit status for a run's exit reason: 0 if it completed, 1 if it stopped.
int finish(const std::string& exit, bool speaks) {
  if (exit == "completed") return 0;
  if (speaks) fmt::print(stderr, "spam-run: stopped: {} (see run.json for the hint)\n", exit);
  return 1;
}
// Runs spam-run's work. Under MPI, rank 0 alone prints what one process would; a failure ends
// every rank (one rank cannot go on alone: the others would wait for it), each failing rank
// printing its message with its rank.
int run_ranks(int argc, char** argv);
}  // namespace

int main(int argc, char** argv) {
  // OpenMP threads wait for work by sleeping, not spinning, unless OMP_WAIT_POLICY says
  // otherwise: on a machine shared with other work, spinning threads that outnumber the free
  // cores slow every parallel region to the scheduler's time slice (a two-thread run beside two
  // busy cores took 4x as long as one thread; sleeping, 1.4x), and unloaded runs lose nothing
  // measurable. libgomp reads the variable when it loads, before main, so it is set and the
  // program started again.
  if (!std::getenv("OMP_WAIT_POLICY") && ::setenv("OMP_WAIT_POLICY", "PASSIVE", 1) == 0) ::execv("/proc/self/exe", argv);
  return run_ranks(argc, argv);
}

namespace {
int run_ranks(int argc, char** argv) {
  std::shared_ptr<spam::Communicator> comm;
  try {
    comm = spam::app::start_mpi(argc, argv);
  } catch (const std::exception& e) {
    fmt::print(stderr, "spam-run: {}\n", e.what());
    return 2;
  }
  const bool several = comm && comm->size() > 1;
  const bool speaks = !comm || comm->rank() == 0;
  const auto fail = [&](int status, const std::string& message) {
    if (speaks || several) fmt::print(stderr, "spam-run{}: {}\n", several ? fmt::format(" (rank {})", comm->rank()) : "", message);
    if (several) spam::app::abort_mpi(status);
    spam::app::finish_mpi();
    return status;
  };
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
  std::string grid;
  cli.add_option("--grid", grid, "under mpirun, the domains along each axis, as 2x2 or 4x2x1 (LAMMPS's processors; default: the grid with the fewest ghosts)")
      ->type_name("NxM[xK]")
      ->check([](const std::string& g) {
        return spam::app::parse_grid(g).empty() ? std::string("give positive counts joined by x, as 2x2 or 4x2x1") : std::string();
      });
  bool force = false;
  cli.add_flag("--force", force, "write into an output directory spam-run did not make, or that holds another case's output");
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help prints and exits 0; a bad option is a usage error, exit status 2 as for a bad case.
    const int status = speaks ? cli.exit(e) : (e.get_exit_code() == 0 ? 0 : 2);
    spam::app::finish_mpi();
    return status == 0 ? 0 : 2;
  }

  if (threads > 0) {
    omp_set_num_threads(threads);
  } else if (several && !std::getenv("OMP_NUM_THREADS")) {
    // Ranks times threads no more than the cores: the host's cores shared among its ranks.
    const char* local = std::getenv("OMPI_COMM_WORLD_LOCAL_SIZE");
    const int here = local ? std::max(1, std::atoi(local)) : 1;
    omp_set_num_threads(std::max(1, omp_get_num_procs() / here));
  }
  if (restart.empty() && case_path.empty()) return fail(2, "give a case to run, or --restart OUT\n" + cli.help());
  if (!restart.empty() && (!out.empty() || !sets.empty() || check || force)) {
    return fail(2, "--restart goes on with the case and overrides kept in the checkpoint; it takes no -o, --set, --check or --force");
  }
  spam::app::RunOptions options;
  options.progress = !quiet && ::isatty(STDERR_FILENO);
  options.quiet = quiet;
  options.force = force;
  if (checkpoint_minutes >= 0.0) options.checkpoint_minutes = checkpoint_minutes;
  options.interrupt = &interrupt_requested;
  options.comm = comm;
  options.grid = spam::app::parse_grid(grid);
  if (!grid.empty() && spam::app::domains(options.grid) != (comm ? comm->size() : 1)) {
    return fail(2, fmt::format("--grid {} makes {} domains, not one for each of the {} ranks", grid, spam::app::domains(options.grid), comm ? comm->size() : 1));
  }
  options.quiet = quiet || !speaks;
  options.progress = options.progress && speaks;
  try {
    int status = 0;
    if (!restart.empty()) {
      status = finish(spam::app::restart_case(restart, options), speaks);
    } else {
      const auto file = spam::app::case_file(case_path);
      const spam::CaseDocument doc = spam::app::load_case(file, sets);
      if (check) {
        spam::app::check_case(doc);
        if (!options.quiet) fmt::print("{}: ok\n", file.string());
      } else {
        const auto info = spam::app::read_case_info(doc.root());
        options.out = out.empty() ? std::filesystem::path("out") / info.name : std::filesystem::path(out);
        status = finish(spam::app::run_case(doc, options), speaks);
      }
    }
    spam::app::finish_mpi();
    return status;
  } catch (const spam::CheckpointError& e) {
    return fail(2, e.what());
  } catch (const spam::ConfigError& e) {
    return fail(2, e.what());
  } catch (const spam::app::OutputError& e) {
    return fail(3, fmt::format("stopped: {}; the files written before it are whole, and spam-run --restart goes on from the last checkpoint", e.what()));
  } catch (const std::exception& e) {
    return fail(3, fmt::format("error: {}", e.what()));
  }
}
}  // namespace
