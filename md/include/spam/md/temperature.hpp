#pragma once
// Kinetic (Eq. 4) and configurational (Eq. 5) temperatures of a group, as thermo columns:
//   D N kT_kinetic = sum m v^2,     kT_configurational = sum F^2 / sum grad^2 Phi,
// with F and grad^2 Phi from the conservative terms (System::configurational). The kinetic
// temperature is measured in the laboratory frame (no flow velocity is subtracted).
#include <algorithm>
#include <array>
#include <string>
#include <vector>

#include "spam/core/diagnostic.hpp"

namespace spam::md {

template <int D>
class GroupTemperature final : public Diagnostic<D> {
 public:
  GroupTemperature(std::string label, GroupSelector groups) : label_(std::move(label)), groups_(std::move(groups)) {}
  std::string_view name() const override { return "temperature"; }
  std::vector<std::string> columns() const override { return {"T_kinetic_" + label_, "T_configurational_" + label_}; }

  bool distributed() const override { return true; }
  void values(System<D>& s, const State<D>& y, double t, std::vector<double>& out) override {
    s.configurational(t, y, forces_, laplacian_);
    std::array<double, 4> sums{};  // sum m v^2, F^2, grad^2 Phi and the count, over every rank
    auto& [mv2, f2, lap, n] = sums;
    for (std::size_t i = 0; i < s.owned(y); ++i) {
      if (!groups_(s.particles().group[i])) continue;
      mv2 += s.mass(i) * y.v().col(Eigen::Index(i)).squaredNorm();
      f2 += forces_.col(Eigen::Index(i)).squaredNorm();
      lap += laplacian_[i];
      n += 1.0;
    }
    s.sum_over_ranks(sums);
    out.push_back(n > 0.0 ? mv2 / (D * n) : 0.0);
    out.push_back(lap != 0.0 ? f2 / lap : 0.0);
  }

 private:
  std::string label_;
  GroupSelector groups_;
  Columns<D> forces_;
  std::vector<double> laplacian_;
};

}  // namespace spam::md
