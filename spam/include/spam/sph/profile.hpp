#pragma once
// A time-averaged profile of a per-particle quantity along one axis (the SPAM density of an
// equilibrated column, Fig. 12): from time `start` on, every `every` steps, the particles are
// binned by their coordinate along `axis` into bins of width `width` from `origin`, and the
// bin's mean of the quantity is accumulated. Written as OUT/<file> with columns
// <axis name>,<quantity>,samples (the particle-samples in the bin). The quantity is a state
// field or an array a term publishes for frames (Term::particle_arrays: "density", "pressure").
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "spam/core/diagnostic.hpp"

namespace spam::sph {

/// The per-particle values of `quantity`: a state field, or an array a term publishes.
template <int D>
std::vector<double> particle_values(System<D>& s, const State<D>& y, double t, const std::string& quantity) {
  const auto& fields = y.layout().fields;
  if (std::find(fields.begin(), fields.end(), quantity) != fields.end()) {
    const auto f = y.field(y.field_index(quantity));
    return {f.begin(), f.end()};
  }
  for (auto& [name, v] : s.particle_arrays(t, y))
    if (name == quantity) return std::move(v);
  throw std::invalid_argument("no per-particle quantity named " + quantity);
}

/// The same for several quantities, in their order, the terms' arrays made at most once.
template <int D>
std::vector<std::vector<double>> particle_values(System<D>& s, const State<D>& y, double t, const std::vector<std::string>& quantities) {
  const auto& fields = y.layout().fields;
  std::optional<std::vector<std::pair<std::string, std::vector<double>>>> arrays;
  std::vector<std::vector<double>> out;
  for (const std::string& q : quantities) {
    if (std::find(fields.begin(), fields.end(), q) != fields.end()) {
      const auto f = y.field(y.field_index(q));
      out.emplace_back(f.begin(), f.end());
      continue;
    }
    if (!arrays) arrays = s.particle_arrays(t, y);
    const auto it = std::find_if(arrays->begin(), arrays->end(), [&](const auto& a) { return a.first == q; });
    if (it == arrays->end()) throw std::invalid_argument("no per-particle quantity named " + q);
    out.push_back(it->second);
  }
  return out;
}

/// Tension in a SPAM fluid (the regions of Fig. 13): thermo columns tensile_fraction, the
/// fraction of particles whose pressure is negative (pulled on, in this code's sign; the
/// paper's figure shades them as "positive pressure"), and min_pressure.
template <int D>
class Tension final : public Diagnostic<D> {
 public:
  std::string_view name() const override { return "tension"; }
  std::vector<std::string> columns() const override { return {"tensile_fraction", "min_pressure"}; }
  bool distributed() const override { return true; }
  void values(System<D>& s, const State<D>& y, double t, std::vector<double>& out) override {
    const std::vector<double> p = particle_values(s, y, t, "pressure");
    std::array<double, 2> counts{0.0, double(s.owned(y))};  // tensile, all (this rank's own particles)
    double low = 0.0;
    for (std::size_t i = 0; i < s.owned(y); ++i) {
      counts[0] += p[i] < 0.0;
      low = std::min(low, p[i]);
    }
    s.sum_over_ranks(counts);
    out.push_back(counts[1] > 0.0 ? counts[0] / counts[1] : 0.0);
    out.push_back(-s.max_over_ranks(-low));
  }
};

/// The terms' observables (Term::observables: a SPAM wall's heat flow, the Nusselt number) as
/// thermo columns, and their averages from time `start` on in run.json (under the same names).
template <int D>
class Observables final : public Diagnostic<D> {
 public:
  Observables(std::vector<std::string> names, double start) : names_(std::move(names)), start_(start), sum_(names_.size(), 0.0) {}
  std::string_view name() const override { return "observables"; }
  bool distributed() const override { return true; }  // (a term's observables are its sums over every rank: Term::observables)
  std::vector<std::string> columns() const override { return names_; }
  void values(System<D>& s, const State<D>& y, double t, std::vector<double>& out) override {
    const auto now = s.observables(t, y);
    for (std::size_t k = 0; k < names_.size(); ++k) {
      double v = std::numeric_limits<double>::quiet_NaN();
      for (const auto& [n, value] : now)
        if (n == names_[k]) v = value;
      out.push_back(v);
      if (t >= start_) sum_[k] += v;
    }
    if (t >= start_) ++samples_;
  }
  std::vector<std::pair<std::string, double>> results() const override {
    std::vector<std::pair<std::string, double>> r;
    for (std::size_t k = 0; k < names_.size(); ++k) r.emplace_back(names_[k], samples_ ? sum_[k] / double(samples_) : 0.0);
    return r;
  }
  void save(ArchiveWriter& w) const override {
    w.u64(samples_);
    w.array(sum_);
  }
  void load(ArchiveReader& r, const State<D>&) override {
    samples_ = r.u64("observable samples");
    sum_ = r.array<double>("observable sums", names_.size());
  }

 private:
  std::vector<std::string> names_;
  double start_;
  std::vector<double> sum_;
  std::uint64_t samples_ = 0;
};

template <int D>
class AxisProfile final : public Diagnostic<D> {
 public:
  /// The particles of `groups` only (default every one).
  AxisProfile(std::string quantity, int axis, double origin, double width, std::size_t bins, double start, std::uint64_t every,
              std::string file, GroupSelector groups = {})
      : quantity_(std::move(quantity)), axis_(axis), origin_(origin), width_(width), start_(start), every_(every),
        file_(std::move(file)), groups_(std::move(groups)), sum_(bins, 0.0), count_(bins, 0.0) {}
  std::string_view name() const override { return "profile"; }
  bool even_steps() const override { return true; }
  bool distributed() const override { return true; }

  /// A sample's bins are summed over the own particles, then over the ranks (every rank then
  /// holds the whole profile).
  void after_step(System<D>& s, const State<D>& y, double t, double) override {
    if (t < start_ || ++step_ % every_ != 0) return;
    const std::vector<double> q = particle_values(s, y, t, quantity_);
    const std::size_t bins = sum_.size();
    sample_.assign(2 * bins, 0.0);  // sums, then counts
    for (std::size_t i = 0; i < s.owned(y); ++i) {
      if (!groups_(s.particles().group[i])) continue;
      const double b = std::floor((y.x()(axis_, Eigen::Index(i)) - origin_) / width_);
      if (b < 0.0 || b >= double(bins)) continue;
      sample_[std::size_t(b)] += q[i];
      sample_[bins + std::size_t(b)] += 1.0;
    }
    s.sum_over_ranks(sample_);
    for (std::size_t b = 0; b < bins; ++b) {
      sum_[b] += sample_[b];
      count_[b] += sample_[bins + b];
    }
  }
  std::vector<Table> tables() const override {
    Table t{file_, {std::string(1, "xyz"[axis_]), quantity_, "samples"}, {}};
    for (std::size_t b = 0; b < sum_.size(); ++b) {
      if (count_[b] > 0.0) t.rows.push_back({origin_ + (double(b) + 0.5) * width_, sum_[b] / count_[b], count_[b]});
    }
    return {t};
  }
  void save(ArchiveWriter& w) const override {
    w.u64(step_);
    w.array(sum_);
    w.array(count_);
  }
  void load(ArchiveReader& r, const State<D>&) override {
    step_ = r.u64("profile steps");
    sum_ = r.array<double>("profile sums", sum_.size());
    count_ = r.array<double>("profile counts", sum_.size());
  }

 private:
  std::string quantity_;
  int axis_;
  double origin_, width_, start_;
  std::uint64_t every_, step_ = 0;
  std::string file_;
  GroupSelector groups_;
  std::vector<double> sum_, count_, sample_;
};

}  // namespace spam::sph
