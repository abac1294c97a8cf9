#pragma once
// A pair potential read from a table in LAMMPS's `pair_style table` format:
//   # comments
//   KEYWORD
//   N 1000 R 0.5 2.5        (or RSQ rlo rhi: r^2 evenly spaced; or neither: r as listed)
//                           (FPRIME fplo fphi may follow; it is not needed here)
//   1 0.5 e f               (index, r, energy, force = -dE/dr), N rows
// several keyworded tables to a file. Between the rows the energy is the cubic Hermite
// interpolant with the table's forces as its slopes, and the force is minus its derivative:
// force and energy are consistent to round-off (a Verlet run conserves the interpolated energy),
// and both are exact at the rows. The error is fourth order in the row spacing for the energy,
// third for the force. Beyond the cutoff (the last row, or less) the potential is zero, as in
// LAMMPS; a pair closer than the first row has no value: its energy and force are NaN, so that
// the run stops at once on a non-finite force (LAMMPS stops with "Pair distance < table inner
// cutoff").
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "spam/md/pair_potentials.hpp"

namespace spam::md {

struct PairTable {
  std::vector<double> r, e, f;  ///< the rows: r ascending, energy, force -dE/dr
  double spacing = 0.0;         ///< the rows' r spacing where it is even (R keyword or even r), else 0
};

/// Reads table `keyword` of `path`. Throws std::runtime_error("path:line: what") on a malformed
/// table: no such keyword, a bad parameter line, rows missing or malformed, r not increasing.
inline PairTable read_pair_table(const std::filesystem::path& path, const std::string& keyword) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot read the table file", path.string()));
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l.substr(0, l.find('#')));
  const auto words = [](const std::string& l) {
    std::vector<std::string> w;
    std::istringstream s(l);
    for (std::string x; s >> x;) w.push_back(x);
    return w;
  };
  const auto number = [](const std::string& x, double& v) {
    char* end = nullptr;
    v = std::strtod(x.c_str(), &end);
    return end && *end == '\0' && end != x.c_str() && std::isfinite(v);
  };
  const auto fail = [&](std::size_t k, const std::string& what) {
    return std::runtime_error(fmt::format("{}:{}: {}", path.string(), k + 1, what));
  };
  std::size_t k = 0;
  while (k < lines.size() && !(words(lines[k]).size() == 1 && words(lines[k])[0] == keyword)) ++k;
  if (k == lines.size()) throw std::runtime_error(fmt::format("{}: no table named {}", path.string(), keyword));
  ++k;
  while (k < lines.size() && words(lines[k]).empty()) ++k;
  if (k == lines.size()) throw fail(k - 1, "expected the table's parameter line (N count, then R or RSQ lo hi if given)");
  const std::vector<std::string> p = words(lines[k]);
  double n = 0.0, lo = 0.0, hi = 0.0;
  enum { listed, even_r, even_r2 } spacing = listed;
  if (p.size() < 2 || p[0] != "N" || !number(p[1], n) || n < 2 || n != std::floor(n) || n > 1e8)
    throw fail(k, "expected \"N count\" (a whole count of rows, at least 2) first on the parameter line");
  for (std::size_t w = 2; w < p.size();) {
    if (p[w] == "R" || p[w] == "RSQ") {
      if (w + 2 >= p.size() || !number(p[w + 1], lo) || !number(p[w + 2], hi) || !(0.0 < lo && lo < hi))
        throw fail(k, fmt::format("expected {} lo hi with 0 < lo < hi", p[w]));
      spacing = p[w] == "R" ? even_r : even_r2;
      w += 3;
    } else if (p[w] == "FPRIME") {
      double a, b;
      if (w + 2 >= p.size() || !number(p[w + 1], a) || !number(p[w + 2], b)) throw fail(k, "expected FPRIME fplo fphi");
      w += 3;
    } else {
      throw fail(k, fmt::format("parameter \"{}\": expected R, RSQ or FPRIME (BITMAP tables are not read)", p[w]));
    }
  }
  PairTable t;
  const std::size_t rows = std::size_t(n);
  for (++k; k < lines.size() && t.r.size() < rows; ++k) {
    const std::vector<std::string> w = words(lines[k]);
    if (w.empty()) continue;
    double index, r, e, f;
    if (w.size() != 4 || !number(w[0], index) || !number(w[1], r) || !number(w[2], e) || !number(w[3], f))
      throw fail(k, "expected a row: index, r, energy, force (four numbers)");
    if (index != double(t.r.size() + 1)) throw fail(k, fmt::format("expected row {}, got index {}", t.r.size() + 1, w[0]));
    const double i = double(t.r.size()) / double(rows - 1);
    if (spacing == even_r) r = lo + (hi - lo) * i;
    if (spacing == even_r2) r = std::sqrt(lo * lo + (hi * hi - lo * lo) * i);
    if (!(r > 0.0)) throw fail(k, "expected r > 0");
    if (!t.r.empty() && !(r > t.r.back())) throw fail(k, fmt::format("expected r to increase, but {} follows {}", r, t.r.back()));
    t.r.push_back(r), t.e.push_back(e), t.f.push_back(f);
  }
  if (t.r.size() < rows)
    throw std::runtime_error(fmt::format("{}: table {} declares {} rows and holds {}", path.string(), keyword, rows, t.r.size()));
  if (spacing == even_r) t.spacing = (hi - lo) / double(rows - 1);
  return t;
}

class TablePotential {
 public:
  /// The potential of `table` up to `cutoff` (at most the last row's r).
  TablePotential(std::shared_ptr<const PairTable> table, double cutoff) : t_(std::move(table)), rc_(cutoff), rc2_(cutoff * cutoff) {}
  double cutoff() const { return rc_; }

  [[gnu::always_inline]] Pair evaluate(double r2) const {
    if (r2 >= rc2_) return {};
    const PairTable& t = *t_;
    const double r = std::sqrt(r2);
    if (r < t.r.front()) {
      const double nan = std::numeric_limits<double>::quiet_NaN();
      return {nan, nan, nan};
    }
    std::size_t k;
    if (t.spacing > 0.0) {
      k = std::min(std::size_t((r - t.r.front()) / t.spacing), t.r.size() - 2);
    } else {
      k = std::size_t(std::upper_bound(t.r.begin(), t.r.end(), r) - t.r.begin());
      k = std::min(std::max<std::size_t>(k, 1), t.r.size() - 1) - 1;
    }
    const double h = t.r[k + 1] - t.r[k], s = (r - t.r[k]) / h;
    const double e0 = t.e[k], e1 = t.e[k + 1], m0 = -t.f[k] * h, m1 = -t.f[k + 1] * h;  // slopes dE/ds
    const double s2 = s * s, s3 = s2 * s;
    const double energy = (2 * s3 - 3 * s2 + 1) * e0 + (s3 - 2 * s2 + s) * m0 + (-2 * s3 + 3 * s2) * e1 + (s3 - s2) * m1;
    const double de = ((6 * s2 - 6 * s) * (e0 - e1) + (3 * s2 - 4 * s + 1) * m0 + (3 * s2 - 2 * s) * m1) / h;
    const double d2e = ((12 * s - 6) * (e0 - e1) + (6 * s - 4) * m0 + (6 * s - 2) * m1) / (h * h);
    return {energy, -de / r, d2e};
  }

 private:
  std::shared_ptr<const PairTable> t_;
  double rc_, rc2_;
};

}  // namespace spam::md
