// The Communicator on MPI (the only file that includes <mpi.h>), and its start and end.
#include "spam/app/mpi.hpp"

#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#ifdef SPAM_HAVE_MPI
#include <mpi.h>
#endif

namespace spam::app {

namespace {

// How many ranks a launcher started, from its environment (0: no launcher).
int launched_ranks() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE"}) {
    if (const char* v = std::getenv(name)) return std::atoi(v);
  }
  return std::getenv("PMIX_RANK") ? 1 : 0;
}

#ifdef SPAM_HAVE_MPI
bool initialised = false;

class MpiCommunicator final : public Communicator {
 public:
  MpiCommunicator() {
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
  }
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  void sum(std::span<double> v) override { MPI_Allreduce(MPI_IN_PLACE, v.data(), count(v.size()), MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD); }
  void max(std::span<double> v) override { MPI_Allreduce(MPI_IN_PLACE, v.data(), count(v.size()), MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD); }
  void shift(int to, std::span<const double> out, int from, std::span<double> in) override {
    MPI_Sendrecv(out.data(), count(out.size()), MPI_DOUBLE, peer(to), kTag, in.data(), count(in.size()), MPI_DOUBLE, peer(from), kTag,
                 MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  }
  void shift(int to, std::span<const double> out, int from, std::vector<double>& in) override {
    std::uint64_t mine = out.size(), theirs = 0;
    MPI_Sendrecv(&mine, 1, MPI_UINT64_T, peer(to), kTag, &theirs, 1, MPI_UINT64_T, peer(from), kTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    in.resize(from < 0 ? 0 : theirs);
    shift(to, out, from, std::span<double>(in));
  }
  std::vector<std::vector<double>> all_to_all(const std::vector<std::vector<double>>& out) override {
    const std::size_t p = std::size_t(size_);
    std::vector<int> send(p), recv(p), sdisp(p), rdisp(p);
    std::vector<double> flat;
    for (std::size_t r = 0; r < send.size(); ++r) {
      sdisp[r] = count(flat.size());
      send[r] = count(out[r].size());
      flat.insert(flat.end(), out[r].begin(), out[r].end());
    }
    MPI_Alltoall(send.data(), 1, MPI_INT, recv.data(), 1, MPI_INT, MPI_COMM_WORLD);
    int total = 0;
    for (std::size_t r = 0; r < recv.size(); ++r) rdisp[r] = total, total += recv[r];
    std::vector<double> in(static_cast<std::size_t>(total));
    MPI_Alltoallv(flat.data(), send.data(), sdisp.data(), MPI_DOUBLE, in.data(), recv.data(), rdisp.data(), MPI_DOUBLE, MPI_COMM_WORLD);
    std::vector<std::vector<double>> by_rank(p);
    for (std::size_t r = 0; r < by_rank.size(); ++r) by_rank[r].assign(in.begin() + rdisp[r], in.begin() + rdisp[r] + recv[r]);
    return by_rank;
  }
  std::vector<double> gather(std::span<const double> v, int root) override {
    const int mine = count(v.size());
    std::vector<int> counts(rank_ == root ? std::size_t(size_) : 0), disp(counts.size());
    MPI_Gather(&mine, 1, MPI_INT, counts.data(), 1, MPI_INT, root, MPI_COMM_WORLD);
    int total = 0;
    for (std::size_t r = 0; r < counts.size(); ++r) disp[r] = total, total += counts[r];
    std::vector<double> all(static_cast<std::size_t>(total));
    MPI_Gatherv(v.data(), mine, MPI_DOUBLE, all.data(), counts.data(), disp.data(), MPI_DOUBLE, root, MPI_COMM_WORLD);
    return all;
  }

 private:
  static constexpr int kTag = 17;
  static int peer(int r) { return r < 0 ? MPI_PROC_NULL : r; }
  static int count(std::size_t n) {
    if (n > std::size_t(2147483647)) throw std::runtime_error("an MPI message of more than 2^31 values");
    return int(n);
  }
  int rank_ = 0, size_ = 1;
};
#endif

}  // namespace

std::shared_ptr<Communicator> start_mpi(int& argc, char**& argv) {
  const int ranks = launched_ranks();
  if (ranks == 0) return nullptr;
#ifdef SPAM_HAVE_MPI
  MPI_Init(&argc, &argv);
  initialised = true;
  return std::make_shared<MpiCommunicator>();
#else
  (void)argc;
  (void)argv;
  if (ranks > 1) {
    throw std::runtime_error("this spam-run was built without MPI, so " + std::to_string(ranks) +
                             " ranks would each run the whole case; install libopenmpi-dev and build again, or run it without mpirun");
  }
  return nullptr;
#endif
}

void finish_mpi() {
#ifdef SPAM_HAVE_MPI
  if (initialised) MPI_Finalize();
  initialised = false;
#endif
}

void abort_mpi(int status) {
#ifdef SPAM_HAVE_MPI
  if (initialised) MPI_Abort(MPI_COMM_WORLD, status);
#endif
  std::exit(status);
}

}  // namespace spam::app
