#pragma once
// The radial distribution function g(r) of group B around group A, time-averaged (LAMMPS's
// compute rdf with fix ave/time): every `every` steps from time `start`, each ordered pair
// (i in A, j in B, i != j) closer than r_max adds to the histogram of its distance, and
//   g(r_k) = counts_k / (sum over samples of (n_A n_B - n_AB) / V  x  shell_k),
// the counts over those of an ideal gas of the same density (n_AB the particles in both groups,
// shell_k the bin's length, area or volume: 2 dr, pi (r2^2 - r1^2), 4/3 pi (r2^3 - r1^3)).
// The coordination number n(r), the mean count of B particles within r of an A particle, is
// written beside it. The pairs come from the shared neighbour list (r_max within its cutoff).
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "spam/core/diagnostic.hpp"

namespace spam::md {

template <int D>
class RadialDistribution final : public Diagnostic<D> {
 public:
  RadialDistribution(double r_max, std::size_t bins, double start, std::uint64_t every, GroupSelector a, GroupSelector b, std::string file)
      : r_max_(r_max), start_(start), every_(every), a_(std::move(a)), b_(std::move(b)), file_(std::move(file)), counts_(bins, 0.0) {}
  std::string_view name() const override { return "rdf"; }
  bool even_steps() const override { return true; }

  // (Distributed: a rank counts its own particles and the pairs it lists, each pair on one rank
  // alone; each sample's counts are summed over the ranks, so that every rank, and the
  // checkpoint rank 0 writes, holds the whole histogram.)
  bool distributed() const override { return true; }

  void after_step(System<D>& s, const State<D>& y, double t, double) override {
    if (t < start_ || ++step_ % every_ != 0) return;
    const NeighbourList<D>& nl = *s.neighbours_for(y);
    const auto& g = s.particles().group;
    const auto x = y.x();
    const double dr = r_max_ / double(counts_.size());
    // This sample's counts, then na, nb and nab.
    std::vector<double>& sample = sample_;
    sample.assign(counts_.size() + 3, 0.0);
    double &na = sample[counts_.size()], &nb = sample[counts_.size() + 1], &nab = sample[counts_.size() + 2];
    for (std::size_t i = 0; i < s.owned(y); ++i) {
      const bool ia = a_(g[i]), ib = b_(g[i]);
      na += ia, nb += ib, nab += ia && ib;
      if (!ia && !ib) continue;
      for (const std::uint32_t j : nl.neighbours(i)) {
        const int ordered = int(ia && b_(g[j])) + int(ib && a_(g[j]));
        if (!ordered) continue;
        const double r = s.box().minimum_image(Vec<D>(x.col(Eigen::Index(i)) - x.col(j))).norm();
        if (r < r_max_) sample[std::min(counts_.size() - 1, std::size_t(r / dr))] += ordered;
      }
    }
    s.sum_over_ranks(sample);
    for (std::size_t k = 0; k < counts_.size(); ++k) counts_[k] += sample[k];
    pair_density_ += (na * nb - nab) / s.box().length().prod();
    centres_ += na;
    ++samples_;
  }

  /// g(r) at the bin centres.
  std::vector<double> g() const {
    std::vector<double> out(counts_.size(), 0.0);
    if (pair_density_ <= 0.0) return out;
    const double dr = r_max_ / double(counts_.size());
    for (std::size_t k = 0; k < out.size(); ++k) out[k] = counts_[k] / (pair_density_ * shell(double(k) * dr, double(k + 1) * dr));
    return out;
  }
  std::size_t samples() const { return samples_; }

  std::vector<std::pair<std::string, double>> results() const override { return {{"rdf_samples", double(samples_)}}; }

  std::vector<Table> tables() const override {
    Table t{file_, {"r", "g", "coordination"}, {}};
    const std::vector<double> gr = g();
    const double dr = r_max_ / double(counts_.size());
    double sum = 0.0;
    for (std::size_t k = 0; k < gr.size(); ++k) {
      sum += counts_[k];
      t.rows.push_back({(double(k) + 0.5) * dr, gr[k], centres_ > 0.0 ? sum / centres_ : 0.0});
    }
    return {t};
  }

  void save(ArchiveWriter& w) const override {
    w.u64(step_);
    w.u64(samples_);
    w.f64(pair_density_);
    w.f64(centres_);
    w.array(counts_);
  }
  void load(ArchiveReader& r, const State<D>&) override {
    step_ = r.u64("rdf steps");
    samples_ = r.u64("rdf samples");
    pair_density_ = r.f64("rdf pair density");
    centres_ = r.f64("rdf centres");
    counts_ = r.array<double>("rdf histogram", counts_.size());
  }

 private:
  // The length, area or volume between radii r1 and r2.
  static double shell(double r1, double r2) {
    if constexpr (D == 1) return 2.0 * (r2 - r1);
    if constexpr (D == 2) return std::numbers::pi * (r2 * r2 - r1 * r1);
    return 4.0 / 3.0 * std::numbers::pi * (r2 * r2 * r2 - r1 * r1 * r1);
  }

  double r_max_, start_;
  std::uint64_t every_, step_ = 0, samples_ = 0;
  GroupSelector a_, b_;
  std::string file_;
  std::vector<double> counts_;
  std::vector<double> sample_;  // after_step()'s scratch
  double pair_density_ = 0.0, centres_ = 0.0;  // sums over the samples
};

}  // namespace spam::md
