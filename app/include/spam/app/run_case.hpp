#pragma once
// Runs a loaded case and writes its outputs: the body of spam-run, callable from tests.
#include <csignal>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "spam/core/communicator.hpp"
#include "spam/core/config.hpp"

namespace spam::app {

struct RunOptions {
  std::filesystem::path out;   ///< output directory
  bool progress = false;       ///< print a progress line (on a terminal)
  bool quiet = false;          ///< no summary on stdout
  bool force = false;          ///< write into a directory spam-run did not make, or another case's
  /// Wall-clock minutes between checkpoints, over the case's [checkpoint] wall_minutes (0: none).
  std::optional<double> checkpoint_minutes;
  /// Set (by a signal handler) to stop the run cleanly after the current step.
  const volatile std::sig_atomic_t* interrupt = nullptr;
  /// The ranks of an MPI run (app/mpi.hpp); null or one rank: the whole case in this process.
  std::shared_ptr<Communicator> comm;
  /// Domains along each axis under mpirun (--grid, LAMMPS's `processors`); empty: the grid with
  /// the fewest ghosts (Domain::choose_grid).
  std::vector<int> grid;
};

/// Makes `out` this case's output directory. Refuses (ConfigError) a non-empty directory that
/// spam-run did not make, or that holds another case's output, unless `force`. In a directory
/// spam-run made, removes the earlier run's frames, collections, checkpoint, thermo.csv and
/// run.json. Marks the directory with OUT/.spam-run holding the case name.
void claim_output(const std::filesystem::path& out, const std::string& case_name, bool force);

/// Builds and runs the case; returns the exit reason ("completed" or why it stopped).
/// Throws ConfigError for a bad case.
std::string run_case(const CaseDocument& doc, const RunOptions& options);

/// Goes on with the run in `out` from its checkpoint (OUT/checkpoint.bin), which holds the case
/// and its overrides: the outputs continue as if the run had never stopped, and the final state
/// is bitwise that of an uninterrupted run. Throws CheckpointError for a missing, truncated or
/// corrupted checkpoint, or one that does not fit.
std::string restart_case(const std::filesystem::path& out, const RunOptions& options);

/// Reads a checkpoint's bytes as restart_case() would, without running or writing anything (for
/// the fuzzer and tests). Throws CheckpointError or ConfigError.
void check_checkpoint(std::string_view bytes, const std::string& source);

/// Builds the case without running it (spam-run --check). Throws ConfigError.
void check_case(const CaseDocument& doc);

/// A grid of domains as --grid takes it, "2x2" or "4x2x1": the counts, or empty if `text` is
/// not positive integers joined by x (empty text: empty).
std::vector<int> parse_grid(const std::string& text);
/// The domains of a grid: the product of its counts.
int domains(const std::vector<int>& grid);

}  // namespace spam::app
