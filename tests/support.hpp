#pragma once
// Small helpers shared by the test suites: reading files, fresh scratch directories, cases from
// text, thermo rows, and block means with their standard errors.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

#include "spam/app/case_loader.hpp"
#include "spam/app/run_case.hpp"

namespace spam::test {

inline std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// An empty directory under the system's temporary directory, unique to this process and name.
inline std::filesystem::path fresh_dir(const std::string& name) {
  const std::filesystem::path d = std::filesystem::temp_directory_path() / (name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

/// Runs the case file `case_file` (relative to the source tree) with the overrides, quietly, into
/// a fresh directory named after `name`; returns the output directory and the exit reason.
inline std::pair<std::filesystem::path, std::string> run_case(const std::string& name, const std::string& case_file,
                                                              const std::vector<std::string>& overrides) {
  app::RunOptions o;
  o.out = fresh_dir(name) / "run";
  o.quiet = true;
  const auto doc = app::load_case(std::filesystem::path(SPAM_SOURCE_DIR) / case_file, overrides);
  return {o.out, app::run_case(doc, o)};
}

/// The simulation of a case given as text: the [case] table (name, dimension D) and `body`.
template <int D>
Simulation<D> case_from_text(const std::string& name, const std::string& body) {
  const std::string text = "[case]\nname = \"" + name + "\"\ndimension = " + std::to_string(D) + "\n" + body;
  return app::build_simulation<D>(CaseDocument::parse(text, name + ".toml").root());
}

/// Every thermo row of a run, and its extra columns by name.
template <int D>
struct ThermoRows final : Observer<D> {
  std::vector<std::string> names;
  std::vector<ThermoRow> rows;
  void columns(const std::vector<std::string>& c) override { names = c; }
  void thermo(const ThermoRow& r) override { rows.push_back(r); }
  /// Column `name` of every row.
  std::vector<double> operator[](const std::string& name) const {
    std::vector<double> out;
    for (const ThermoRow& r : rows) out.push_back(r.extra[column(name)]);
    return out;
  }
  double at(std::size_t row, const std::string& name) const { return rows[row].extra[column(name)]; }
  std::size_t column(const std::string& name) const {
    const auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end()) throw std::invalid_argument("no thermo column " + name);
    return std::size_t(it - names.begin());
  }
  std::vector<double> kinetic() const {
    std::vector<double> out;
    for (const ThermoRow& r : rows) out.push_back(r.kinetic);
    return out;
  }
};

/// The mean of the series from index `first` on, and its standard error from the means of
/// blocks of `block` samples (longer than the correlation time, so that they are independent).
inline std::pair<double, double> block_mean(const std::vector<double>& s, std::size_t first, std::size_t block) {
  std::vector<double> means;
  for (std::size_t b = first; b + block <= s.size(); b += block)
    means.push_back(std::accumulate(s.begin() + long(b), s.begin() + long(b + block), 0.0) / double(block));
  const double m = std::accumulate(means.begin(), means.end(), 0.0) / double(means.size());
  double v = 0.0;
  for (const double x : means) v += (x - m) * (x - m);
  return {m, std::sqrt(v / double(means.size() - 1) / double(means.size()))};
}

}  // namespace spam::test
