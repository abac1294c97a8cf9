#pragma once
// The load on a body: the force and torque that the rest of the model (a fluid's pressure and
// viscosity, walls, other particles) puts on a group whose motion is prescribed or fixed,
//   F = sum_i m_i (a_i - g),  T = sum_i (x_i - c) x m_i (a_i - g),
// with a_i the accelerations of every term but the constraints (System::unconstrained_
// accelerations, one extra evaluation at each thermo row) and g the terms' uniform field, so
// that the body's own weight is left out. Thermo columns <name>_fx, _fy (, _fz) and the torque
// about the centre c: <name>_torque in 2D, <name>_tx, _ty, _tz in 3D.
#include <array>
#include <string>
#include <vector>

#include "spam/core/diagnostic.hpp"

namespace spam::boundaries {

template <int D>
class Load final : public Diagnostic<D> {
 public:
  Load(std::string name, GroupSelector groups, Vec<D> centre) : name_(std::move(name)), groups_(std::move(groups)), centre_(centre) {}
  std::string_view name() const override { return "load"; }
  bool distributed() const override { return true; }  // (the own particles' shares, summed over the ranks)
  std::vector<std::string> columns() const override {
    std::vector<std::string> c;
    for (int a = 0; a < D; ++a) c.push_back(name_ + "_f" + "xyz"[a]);
    if (D == 2) c.push_back(name_ + "_torque");
    if (D == 3)
      for (int a = 0; a < 3; ++a) c.push_back(name_ + "_t" + "xyz"[a]);
    return c;
  }
  void values(System<D>& s, const State<D>& y, double t, std::vector<double>& out) override {
    State<D> dydt(y.particles(), y.layout());
    s.unconstrained_accelerations(t, y, dydt);
    Vec<D> g = Vec<D>::Zero();
    for (const Term<D>* term : s.terms()) g += term->field_acceleration();
    Vec<D> force = Vec<D>::Zero();
    Eigen::Vector3d torque = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < s.owned(y); ++i) {
      if (!groups_(s.particles().group[i])) continue;
      const Vec<D> f = s.mass(i) * (dydt.v().col(Eigen::Index(i)) - g);
      force += f;
      Eigen::Vector3d r = Eigen::Vector3d::Zero(), f3 = Eigen::Vector3d::Zero();
      r.head<D>() = y.x().col(Eigen::Index(i)) - centre_;
      f3.head<D>() = f;
      torque += r.cross(f3);
    }
    std::array<double, D + 3> sums{};
    for (int a = 0; a < D; ++a) sums[std::size_t(a)] = force[a];
    for (int a = 0; a < 3; ++a) sums[std::size_t(D + a)] = torque[a];
    s.sum_over_ranks(sums);
    for (int a = 0; a < D; ++a) out.push_back(sums[std::size_t(a)]);
    if (D == 2) out.push_back(sums[D + 2]);
    if (D == 3)
      for (int a = 0; a < 3; ++a) out.push_back(sums[std::size_t(D + a)]);
  }

 private:
  std::string name_;
  GroupSelector groups_;
  Vec<D> centre_;
};

}  // namespace spam::boundaries
