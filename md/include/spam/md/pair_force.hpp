#pragma once
// The one pair loop: forces, energy, virial and Laplacian of any pair potential P
// (pair_potentials.hpp) over the shared half neighbour list, the energy and virial also summed
// beside the forces on the steps a thermo row reads (Context::tally). Templated on P so that
// evaluate() inlines; no virtual call per pair. Threaded by particle chunks (parallel.hpp):
// bitwise repeatable for a thread count.
#include <array>
#include <string>
#include <utility>

#include "spam/core/parallel.hpp"
#include "spam/core/simd.hpp"
#include "spam/core/term.hpp"
#include "spam/md/pair_potentials.hpp"

namespace spam::md {

template <int D, class P>
class PairForce final : public Term<D> {
 public:
  /// Acts on the pairs with one particle in `a` and the other in `b` (a = b = all: every pair).
  PairForce(std::string name, P potential, GroupSelector a = {}, GroupSelector b = {})
      : name_(std::move(name)), p_(std::move(potential)), a_(std::move(a)), b_(std::move(b)), rc2_(p_.cutoff() * p_.cutoff()) {}

  std::string_view name() const override { return name_; }
  TermTraits traits() const override { return {.conservative = true, .interparticle = true, .distributed = true}; }
  double cutoff() const override { return p_.cutoff(); }
  const P& potential() const { return p_; }

  void add_rates(const Context<D>& c, const State<D>& y, State<D>& dydt) const override {
    const std::size_t n = y.particles();
    const double inv_m = 1.0 / c.mass;
    auto v = dydt.v();
    // On a step that a thermo row reads (Context::tally) each thread also sums the energy and
    // the virial of its pairs, in a part of its own (scatter_add's threads, in their order).
    const bool tally = c.tally != 0;
    if (tally) tally_parts_.assign(std::size_t(std::max(1, omp_get_max_threads())), Tally{});
    scatter_add(n, std::span<double>(v.data(), std::size_t(v.size())), scratch_, [&](std::size_t begin, std::size_t end, std::span<double> out) {
      Tally* const t = tally ? &tally_parts_[std::size_t(omp_get_thread_num())] : nullptr;
      // Every pair, and the list's fixed images exact (positions never far outside the box at a
      // build): the hand-written loop; otherwise the general one below, with the minimum image.
      if (a_.selects_all() && b_.selects_all() && c.neighbours->exact_images()) {
        if constexpr (vectorisable) {
          if (simd::avx2()) return t ? accelerate_avx2<true>(c, y, begin, end, out.data(), inv_m, t) : accelerate_avx2<false>(c, y, begin, end, out.data(), inv_m, t);
        }
        return t ? accelerate<false, true>(c, y, begin, end, out.data(), inv_m, t) : accelerate<false, false>(c, y, begin, end, out.data(), inv_m, t);
      }
      ColumnsMap<D> a(out.data(), D, Eigen::Index(n));
      for_each_pair(c, y, begin, end, [&](std::size_t i, std::uint32_t j, const Vec<D>& r, const Pair& e) {
        const Vec<D> f = (e.force_over_r * inv_m) * r;
        a.col(Eigen::Index(i)) += f;
        a.col(j) -= f;
        if (t) t->add(e.energy, e.force_over_r, r.data());
      });
    }, c.neighbours->row_starts(), D);  // rows write to i and j > i: D entries a particle
    if (tally) {
      tally_ = tally_parts_[0];
      for (std::size_t k = 1; k < tally_parts_.size(); ++k) tally_.add(tally_parts_[k]);
      tally_stamp_ = c.tally;
    }
  }

  bool tallied(std::uint64_t stamp, double& energy, typename Virial<D>::Matrix& virial) const override {
    if (stamp == 0 || stamp != tally_stamp_) return false;
    energy = tally_.energy;
    for (int a = 0; a < D; ++a)
      for (int b = a; b < D; ++b) virial(a, b) = virial(b, a) = tally_.w[std::size_t(D * a + b)];
    return true;
  }

  double potential_energy(const Context<D>& c, const State<D>& y) const override {
    return parallel_sum(y.particles(), [&](std::size_t begin, std::size_t end) {
      double u = 0.0;
      for_each_pair(c, y, begin, end, [&](std::size_t, std::uint32_t, const Vec<D>&, const Pair& e) { u += e.energy; });
      return u;
    }, c.neighbours->row_starts());
  }

  /// r_ij (-phi'(r)/r) r_ij^T for every pair. The total alone (a thermo row's pressure) is
  /// threaded and takes the force without the energy; shares by particle or by pair are serial.
  void add_virial(const Context<D>& c, const State<D>& y, Virial<D>& w) const override {
    using Matrix = typename Virial<D>::Matrix;
    if (!w.per_particle.empty() || w.on_pair) {
      for_each_pair(c, y, 0, y.particles(), [&](std::size_t i, std::uint32_t j, const Vec<D>& r, const Pair& e) {
        w.add_pair(i, j, r, Vec<D>(e.force_over_r * r));
      });
      return;
    }
    // A central force's virial is symmetric: the upper triangle, summed in plain arrays.
    using Sums = std::array<double, D * D>;
    const Sums sums = parallel_reduce(
        y.particles(),
        [&](std::size_t begin, std::size_t end) {
          Sums m{};
          for_each_pair<true>(c, y, begin, end, [&](std::size_t, std::uint32_t, const Vec<D>& r, double f) {
            for (int a = 0; a < D; ++a) {
              const double fa = f * r[a];
              for (int b = a; b < D; ++b) m[std::size_t(D * a + b)] += fa * r[b];
            }
          });
          return m;
        },
        [](Sums a, const Sums& b) {
          for (std::size_t k = 0; k < a.size(); ++k) a[k] += b[k];
          return a;
        },
        c.neighbours->row_starts());
    Matrix m;
    for (int a = 0; a < D; ++a)
      for (int b = a; b < D; ++b) m(a, b) = m(b, a) = sums[std::size_t(D * a + b)];
    w.total += m;
  }
  bool has_virial() const override { return true; }

  /// grad_i^2 phi(r_ij) = phi'' + (D - 1) phi'/r, the same for both particles.
  void add_laplacian(const Context<D>& c, const State<D>& y, std::span<double> lap) const override {
    scatter_add(y.particles(), lap, scratch_, [&](std::size_t begin, std::size_t end, std::span<double> out) {
      for_each_pair(c, y, begin, end, [&](std::size_t i, std::uint32_t j, const Vec<D>&, const Pair& e) {
        const double l = e.second_derivative - (D - 1) * e.force_over_r;
        out[i] += l;
        out[j] += l;
      });
    }, c.neighbours->row_starts(), 1);
  }

 private:
  // A thread's tally: the energy and the virial's upper triangle (entry D a + b, a <= b).
  struct Tally {
    double energy = 0.0;
    std::array<double, D * D> w{};
    [[gnu::always_inline]] void add(double e, double f, const auto& r) {
      energy += e;
      for (int k = 0; k < D; ++k) {
        const double fk = f * r[k];
        for (int l = k; l < D; ++l) w[std::size_t(D * k + l)] += fk * r[l];
      }
    }
    void add(const Tally& o) {
      energy += o.energy;
      for (std::size_t k = 0; k < w.size(); ++k) w[k] += o.w[k];
    }
  };

  // The hot loop of MD, for a term on every pair: accelerations a (D x N) of the particles
  // i in [begin, end) and their partners, i's sum kept in registers, a partner's added at once.
  // Written on the list's arrays, with a, x and the potential's parameters known not to alias
  // (restrict, a local copy), so that nothing is reloaded per pair.
  //
  // Vectorised: a row's partners four at a time (simd.hpp), the force computed for all four and
  // zeroed by a select beyond the cutoff (no branch to mispredict), the row's remainder as the
  // plain loop does it. A pair's separation and force are computed as in the plain loop; i's
  // sum is taken in four lanes. With AVX2, long rows (3D Lennard-Jones, ~38 listed partners) run
  // 1.6x the plain loop; Lucy's (the free expansion, ~150 listed at density 4), whose plain loop
  // branches unpredictably on the cutoff in an irregular gas, take the square root four at a
  // time. In 2D a partner's position and acceleration move as one 16-byte pair
  // (simd::load_pairs, subtract_pairs): Eq. 27's short rows (~5 listed) gained 7% by it.
  //
  // Rows with no pair across a periodic face (most, NeighbourList::Row::wraps) add no offsets.
  //
  // With Tallies, the energy and the upper triangle of the virial r f r^T of the pairs within the
  // cutoff are summed too (in four lanes where the forces are, added into t at the end), with
  // the force factor before the division by the mass, as add_virial takes it.
  template <bool Vectorised, bool Tallies>
  [[gnu::always_inline]] void accelerate(const Context<D>& c, const State<D>& y, std::size_t begin, std::size_t end, double* __restrict a,
                                         double inv_m, Tally* t) const {
    using simd::Double4;
    const NeighbourList<D>& nl = *c.neighbours;
    const double* __restrict x = y.x().data();
    const Vec<D>* __restrict offset = nl.image_offsets();
    const P p = p_;
    const double rc2 = rc2_;
    [[maybe_unused]] Double4 lane_energy{}, lane_w[D * D] = {};
    [[maybe_unused]] Tally scalar;
    for (std::size_t i = begin; i < end; ++i) {
      double xi[D], ai[D];
      for (int k = 0; k < D; ++k) {
        xi[k] = x[D * i + k];
        ai[k] = 0.0;
      }
      const auto row = nl.row(i);
      std::size_t n = 0;
      if constexpr (Vectorised) {
        Double4 sum[D] = {};
        for (; n + 4 <= row.size; n += 4) {
          std::size_t j[4];
          Double4 r[D], r2;
          four_partners<D>(x, xi, row, offset, n, j, r, r2);
          Double4 f;
          if constexpr (Tallies) {
            const auto within = r2 < rc2;
            const Double4 fo = within ? p.force_over_r(r2) : Double4{};
            f = fo * inv_m;
            lane_energy += within ? energy4(p, r2) : Double4{};
            for (int k = 0; k < D; ++k) {
              const Double4 fk = fo * r[k];
              for (int l = k; l < D; ++l) lane_w[D * k + l] += fk * r[l];
            }
          } else {
            f = r2 < rc2 ? p.force_over_r(r2) * inv_m : Double4{};
          }
          Double4 fr[D];
          for (int k = 0; k < D; ++k) {
            fr[k] = f * r[k];
            sum[k] += fr[k];
          }
          if constexpr (D == 2) {
            double* const aj[4] = {a + 2 * j[0], a + 2 * j[1], a + 2 * j[2], a + 2 * j[3]};
            simd::subtract_pairs(aj, fr[0], fr[1]);
          } else {
            for (int k = 0; k < D; ++k)
              for (int l = 0; l < 4; ++l) a[D * j[l] + k] -= fr[k][l];
          }
        }
        for (int k = 0; k < D; ++k) ai[k] = simd::sum(sum[k]);
      }
      for (; n < row.size; ++n) {
        const std::size_t j = row.j[n];
        double r[D], r2 = 0.0;
        for (int k = 0; k < D; ++k) r[k] = xi[k] - x[D * j + k];
        if (row.wraps) {
          const Vec<D>& o = offset[row.image[n]];
          for (int k = 0; k < D; ++k) r[k] += o[k];
        }
        for (int k = 0; k < D; ++k) r2 += r[k] * r[k];
        if (r2 >= rc2) continue;  // ~30% of the list: skipping their stores pays for the branch
        const double fo = force_over_r(p, r2), f = fo * inv_m;
        if constexpr (Tallies) scalar.add(energy(p, r2), fo, r);
        for (int k = 0; k < D; ++k) {
          ai[k] += f * r[k];
          a[D * j + k] -= f * r[k];
        }
      }
      for (int k = 0; k < D; ++k) a[D * i + k] += ai[k];
    }
    if constexpr (Tallies) {
      if constexpr (Vectorised) {
        scalar.energy += simd::sum(lane_energy);
        for (int k = 0; k < D * D; ++k) scalar.w[std::size_t(k)] += simd::sum(lane_w[k]);
      }
      t->add(scalar);
    }
  }
  // flatten: so that the potential's AVX2-only instructions (simd::sqrt) inline here.
  template <bool Tallies>
  SPAM_TARGET_AVX2 [[gnu::flatten]] void accelerate_avx2(const Context<D>& c, const State<D>& y, std::size_t begin, std::size_t end, double* a, double inv_m,
                                                         Tally* t) const {
    accelerate<true, Tallies>(c, y, begin, end, a, inv_m, t);
  }

  // f(r2) below the cutoff: the potential's force_over_r where it has one, else from evaluate().
  [[gnu::always_inline]] static double force_over_r(const P& p, double r2) {
    if constexpr (vectorisable) {
      return p.force_over_r(r2);
    } else {
      return p.evaluate(r2).force_over_r;
    }
  }
  static constexpr bool vectorisable = requires(const P& p, simd::Double4 r2) { p.force_over_r(r2); };
  // phi(r2) below the cutoff: the potential's energy where it has one, else from evaluate(); on
  // four lanes, lane by lane where the potential has no energy on four.
  [[gnu::always_inline]] static double energy(const P& p, double r2) {
    if constexpr (requires { p.energy(r2); }) {
      return p.energy(r2);
    } else {
      return p.evaluate(r2).energy;
    }
  }
  [[gnu::always_inline]] static simd::Double4 energy4(const P& p, simd::Double4 r2) {
    if constexpr (requires { p.energy(r2); }) {
      return p.energy(r2);
    } else {
      return simd::Double4{p.evaluate(r2[0]).energy, p.evaluate(r2[1]).energy, p.evaluate(r2[2]).energy, p.evaluate(r2[3]).energy};
    }
  }

  // Calls f(i, j, r_ij = x_i - x_j, pair) for every listed pair within the cutoff with i in
  // [begin, end); with ForceOnly, f(i, j, r_ij, -phi'/r) instead.
  template <bool ForceOnly = false, class F>
  void for_each_pair(const Context<D>& c, const State<D>& y, std::size_t begin, std::size_t end, F&& f) const {
    const auto pair = [&](double r2) {
      if constexpr (ForceOnly) {
        return force_over_r(p_, r2);
      } else {
        return p_.evaluate(r2);
      }
    };
    const auto x = y.x();
    const bool all = a_.selects_all() && b_.selects_all();
    if (all) {
      for (std::size_t i = begin; i < end; ++i) {
        c.neighbours->for_each_neighbour(i, x.data(), [&](std::uint32_t j, const Vec<D>& r) {
          const double r2 = r.squaredNorm();
          if (r2 < rc2_) f(i, j, r, pair(r2));
        });
      }
      return;
    }
    const auto& g = c.particles.group;
    for (std::size_t i = begin; i < end; ++i) {
      const bool ia = a_(g[i]), ib = b_(g[i]);
      if (!all && !ia && !ib) continue;
      const Vec<D> xi = x.col(Eigen::Index(i));
      for (const std::uint32_t j : c.neighbours->neighbours(i)) {
        if (!all && !((ia && b_(g[j])) || (ib && a_(g[j])))) continue;
        const Vec<D> r = c.box.minimum_image(Vec<D>(xi - x.col(j)));
        const double r2 = r.squaredNorm();
        if (r2 >= rc2_) continue;
        f(i, j, r, pair(r2));
      }
    }
  }

  std::string name_;
  P p_;
  GroupSelector a_, b_;
  double rc2_;
  mutable ScatterScratch scratch_;
  mutable std::vector<Tally> tally_parts_;  // one a thread, for the evaluation being tallied
  mutable Tally tally_;                     // the sum of the last tallied evaluation, and its stamp
  mutable std::uint64_t tally_stamp_ = 0;
};

}  // namespace spam::md
