#pragma once
// Tethers of each particle to its lattice site x0 (the phi^4 model of Kusnezov and Aoki, the
// paper's Eq. 13, with power 4; a harmonic well with power 2):
//   phi = k/p |x - x0|^p,  F = -k |x - x0|^(p-2) (x - x0),  grad^2 phi = k (p - 2 + D) |x - x0|^(p-2).
#include <cmath>
#include <vector>

#include "spam/core/term.hpp"

namespace spam::md {

template <int D>
class Tether final : public Term<D> {
 public:
  Tether(const Columns<D>& sites, double stiffness, int power, GroupSelector groups)
      : sites_(std::size_t(sites.cols()), {}), k_(stiffness), p_(power), groups_(std::move(groups)) {
    sites_.x() = sites;
  }

  std::string_view name() const override { return "tether"; }
  // (Distributed: the sites are a companion, which travels with its particles.)
  TermTraits traits() const override { return {.conservative = true, .distributed = true}; }

  void add_rates(const Context<D>& c, const State<D>& y, State<D>& dydt) const override {
    auto a = dydt.v();
    for_each(c, y, [&](std::size_t i, const Vec<D>& d, double len2) {
      a.col(Eigen::Index(i)) -= (k_ / c.mass) * power(len2, p_ - 2) * d;
    });
  }
  double potential_energy(const Context<D>& c, const State<D>& y) const override {
    double u = 0.0;
    for_each(c, y, [&](std::size_t, const Vec<D>&, double len2) { u += k_ / p_ * power(len2, p_); });
    return u;
  }
  void add_laplacian(const Context<D>& c, const State<D>& y, std::span<double> lap) const override {
    for_each(c, y, [&](std::size_t i, const Vec<D>&, double len2) { lap[i] += k_ * (p_ - 2 + D) * power(len2, p_ - 2); });
  }
  void permute(std::span<const std::size_t> perm) override { sites_.permute(perm); }
  std::vector<State<D>*> companions() override { return {&sites_}; }

 private:
  template <class F>
  void for_each(const Context<D>& c, const State<D>& y, F&& f) const {
    const auto x = y.x();
    const auto sites = sites_.x();
    for (std::size_t i = 0; i < c.owned_count(); ++i) {
      if (!groups_(c.particles.group[i])) continue;
      // (The whole box: a particle that crossed a periodic face on a cut axis is near its site.)
      const Vec<D> d = c.whole_box().minimum_image(Vec<D>(x.col(Eigen::Index(i)) - sites.col(Eigen::Index(i))));
      f(i, d, d.squaredNorm());
    }
  }

  // |d|^q from |d|^2, for the even powers q = p and p - 2 (p is even or the sqrt is taken).
  static double power(double len2, int q) {
    if (q % 2) return std::pow(len2, 0.5 * q);
    double r = 1.0;
    for (int k = 0; k < q / 2; ++k) r *= len2;
    return r;
  }

  State<D> sites_;  // x: each particle's site, in the particles' order (v unused)
  double k_;
  int p_;
  GroupSelector groups_;
};

}  // namespace spam::md
