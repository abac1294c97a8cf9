#pragma once
// spam-run over MPI: the world communicator where a launcher (mpirun) started the process.
#include <memory>

#include "spam/core/communicator.hpp"

namespace spam::app {

/// Where a launcher started this process (mpirun sets OMPI_COMM_WORLD_SIZE, Hydra PMI_SIZE,
/// PMIx PMIX_RANK): initialises MPI and returns its world communicator. Otherwise null, and MPI
/// is never initialised: a plain spam-run is one rank, as without MPI. Throws std::runtime_error
/// if a launcher started several ranks of a spam-run built without MPI.
std::shared_ptr<Communicator> start_mpi(int& argc, char**& argv);
/// MPI_Finalize, where start_mpi() initialised MPI.
void finish_mpi();
/// Ends every rank at once (MPI_Abort), where one rank cannot go on alone.
[[noreturn]] void abort_mpi(int status);

}  // namespace spam::app
