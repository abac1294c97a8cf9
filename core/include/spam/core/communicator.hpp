#pragma once
// What a domain decomposition asks of the message layer: reductions, a shift between two ranks,
// an all-to-all and a gather, on doubles. The engine knows no MPI: the app implements this on MPI
// (app/src/mpi_communicator.cpp), so that only one file includes <mpi.h>.
#include <span>
#include <vector>

namespace spam {

class Communicator {
 public:
  virtual ~Communicator() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  /// Every rank's values summed (maximised) in place, the same result on every rank.
  virtual void sum(std::span<double> values) = 0;
  virtual void max(std::span<double> values) = 0;
  /// Sends `out` to rank `to` and receives, from rank `from`, exactly in.size() values into `in`
  /// (a rank of -1: nothing sent or received). Every rank calls it at once.
  virtual void shift(int to, std::span<const double> out, int from, std::span<double> in) = 0;
  /// The same where the receiver does not know the count: `in` is resized to what arrives.
  virtual void shift(int to, std::span<const double> out, int from, std::vector<double>& in) = 0;
  /// out[r] goes to rank r; returns what each rank sent here, by rank.
  virtual std::vector<std::vector<double>> all_to_all(const std::vector<std::vector<double>>& out) = 0;
  /// Every rank's values, one after another in rank order, at `root` (empty elsewhere).
  virtual std::vector<double> gather(std::span<const double> values, int root) = 0;

  double sum(double v) {
    sum(std::span<double>(&v, 1));
    return v;
  }
  double max(double v) {
    max(std::span<double>(&v, 1));
    return v;
  }
  bool any(bool b) { return max(b ? 1.0 : 0.0) > 0.0; }
};

}  // namespace spam
