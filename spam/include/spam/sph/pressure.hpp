#pragma once
// The motion loop of a fluid whose stress is its pressure alone: no walls, viscosity, heat
// conduction, artificial terms, XSPH or solid (Fluid::pressure_only). It takes the general loop's
// sums (fluid.hpp) with a scalar stress, and has a vector path (pairs.hpp).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <span>
#include <vector>

#include "spam/core/parallel.hpp"
#include "spam/sph/pairs.hpp"

namespace spam::sph {

namespace detail {
// add_pressure_rates' pair terms for the rows [begin, end) on the vector path: accelerations
// into a, and the work into de and the continuity density into drho where those are not null.
template <int D, class K>
SPAM_TARGET_AVX2 [[gnu::flatten]] void pressure_avx2(const K& kernel, const Context<D>& c, const State<D>& y, const double* __restrict p,
                                                      std::size_t begin, std::size_t end, double* __restrict a, double* __restrict de,
                                                      double* __restrict drho) {
  if constexpr (VectorKernel<K>) {
    using simd::Double4;
    const double* __restrict v = y.v().data();
    const double* const own = c.particles.mass.empty() ? nullptr : c.particles.mass.data();
    const double m = c.mass, h = kernel.range(), h2 = h * h;
    const bool moving = de || drho;  // the velocities are read
    const K w = kernel;
    // Particle i's mass, p / rho^2 and velocity; its sums over the partners in lanes (ai, ei,
    // rhoi) and one by one (sa, se, srho).
    double mi = m, pi = 0.0, vi[D] = {}, sa[D] = {}, se = 0.0, srho = 0.0;
    Double4 ai[D] = {}, ei = {}, rhoi = {};
    walk_rows_by_four<D>(
        *c.neighbours, y.x().data(), begin, end,
        [&](std::size_t i) {
          mi = own ? own[i] : m;
          pi = p[i];
          for (int k = 0; k < D; ++k) {
            vi[k] = v[D * i + std::size_t(k)];
            sa[k] = 0.0;
            ai[k] = Double4{};
          }
          se = srho = 0.0;
          ei = rhoi = Double4{};
        },
        [&](const std::size_t (&j)[4], const Double4 (&r)[D], const Double4& r2) {
          const Double4 f = r2 < h2 ? w.minus_derivative_over_r_within(simd::sqrt(r2)) : Double4{};
          const Double4 mj = four_masses(own, m, j), P = pi + Double4{p[j[0]], p[j[1]], p[j[2]], p[j[3]]};
          Double4 g[D], Pg[D], aj[D];
          for (int k = 0; k < D; ++k) {
            g[k] = -f * r[k];
            Pg[k] = P * g[k];
            ai[k] += mj * -Pg[k];
            aj[k] = mi * -Pg[k];  // what j's acceleration loses
          }
          subtract_at_four<D>(a, j, aj);
          if (!moving) return;
          Double4 vij[D];
          four_differences<D>(v, vi, j, vij);  // v_i - v_j
          if (de) {
            Double4 dot = vij[0] * Pg[0];
            for (int k = 1; k < D; ++k) dot += vij[k] * Pg[k];
            const Double4 work = 0.5 * dot;
            ei += mj * work;
            for (int l = 0; l < 4; ++l) de[j[l]] += mi * work[l];
          }
          if (drho) {
            Double4 dot = vij[0] * g[0];
            for (int k = 1; k < D; ++k) dot += vij[k] * g[k];
            rhoi += mj * dot;
            for (int l = 0; l < 4; ++l) drho[j[l]] += mi * dot[l];
          }
        },
        [&](std::size_t j, const double (&r)[D], double r2) {
          if (r2 >= h2) return;
          const double f = w.minus_derivative_over_r_within(std::sqrt(r2)), mj = own ? own[j] : m, P = pi + p[j];
          double g[D], Pg[D], dot_work = 0.0, dot_rho = 0.0;
          for (int k = 0; k < D; ++k) {
            g[k] = -f * r[k];
            Pg[k] = P * g[k];
            sa[k] += mj * -Pg[k];
            a[D * j + std::size_t(k)] += -mi * -Pg[k];
            const double vk = vi[k] - v[D * j + std::size_t(k)];
            dot_work += vk * Pg[k];
            dot_rho += vk * g[k];
          }
          if (de) {
            se += mj * (0.5 * dot_work);
            de[j] += mi * (0.5 * dot_work);
          }
          if (drho) {
            srho += mj * dot_rho;
            drho[j] += mi * dot_rho;
          }
        },
        [&](std::size_t i) {
          for (int k = 0; k < D; ++k) a[D * i + std::size_t(k)] += simd::sum(ai[k]) + sa[k];
          if (de) de[i] += simd::sum(ei) + se;
          if (drho) drho[i] += simd::sum(rhoi) + srho;
        });
  }
}

// max_i sqrt(c_i^2) + |v_i| over the particles [begin, end), c_i^2 from the equation of state
// `m` at rho_i and p_i = p_over_rho2_i rho_i^2 (sound_speed2_at), v the velocities (D per
// particle): the pressure-only loop's CFL estimate. Four particles at a time on the vector path
// (the same values to round-off: fused multiply-adds), one at a time else.
template <int D, class M>
double signal_at(const M& m, const double* rho, const double* p_over_rho2, const double* v, std::size_t i) {
  double v2 = 0.0;
  for (int k = 0; k < D; ++k) v2 += v[D * i + k] * v[D * i + k];
  return std::sqrt(m.sound_speed2_at(rho[i], p_over_rho2[i] * rho[i] * rho[i])) + std::sqrt(v2);
}
template <int D, class M>
SPAM_TARGET_AVX2 double fastest_signal_avx2(const M& m, const double* __restrict rho, const double* __restrict p_over_rho2,
                                            const double* __restrict v, std::size_t begin, std::size_t end) {
  using simd::Double4;
  Double4 best{};
  std::size_t i = begin;
  for (; i + 4 <= end; i += 4) {
    Double4 r, q, v2{};
    std::memcpy(&r, rho + i, sizeof r);
    std::memcpy(&q, p_over_rho2 + i, sizeof q);
    for (int k = 0; k < D; ++k) {
      const Double4 vk{v[D * i + k], v[D * (i + 1) + k], v[D * (i + 2) + k], v[D * (i + 3) + k]};
      v2 += vk * vk;
    }
    const Double4 s = simd::sqrt(m.sound_speed2_at(r, q * r * r)) + simd::sqrt(v2);
    best = s > best ? s : best;
  }
  double b = simd::max_lane(best);
  for (; i < end; ++i) b = std::max(b, signal_at<D>(m, rho, p_over_rho2, v, i));
  return b;
}
template <int D, class M>
double fastest_signal(const M& m, const double* rho, const double* p_over_rho2, const double* v, std::size_t begin, std::size_t end) {
  if (simd::avx2()) return fastest_signal_avx2<D>(m, rho, p_over_rho2, v, begin, end);
  double b = 0.0;
  for (std::size_t i = begin; i < end; ++i) b = std::max(b, signal_at<D>(m, rho, p_over_rho2, v, i));
  return b;
}
}  // namespace detail

/// The motion loop of a fluid whose stress is its pressure alone (Fluid::pressure_only), with
/// p / rho^2 at every particle in p_over_rho2: per pair, with g = grad_i w_ij and
/// P = p_i / rho_i^2 + p_j / rho_j^2, the motion dv_i/dt = -m_j P g, dv_j/dt = +m_i P g (Eq. 32b),
/// and where the model has them (at.energy, at.density) the work de_i/dt = m_j P v_ij . g / 2 (and
/// the same for j) and the continuity density drho_i/dt = m_j v_ij . g. The same sums in the same
/// order as the general loop, whose tensor P I has zero off-diagonal terms; a scalar here instead
/// of the 2 x 2 or 3 x 3 tensor products and the per-pair tests of the terms the model lacks (in a
/// 2D fluid at 27 neighbours the general loop took 70% of an evaluation).
template <int D, class K>
void add_pressure_rates(const K& w, const Context<D>& c, const State<D>& y, const std::vector<double>& p_over_rho2, const RateOffsets& at,
                        State<D>& dydt, ScatterScratch& scratch) {
  const std::size_t n = y.particles();
  const auto mass = masses(c);
  const auto v = y.v();
  const double* const p = p_over_rho2.data();
  const std::size_t at_v = at.v;
  const bool thermal = bool(at.energy), continuity = bool(at.density);
  const std::size_t at_e = thermal ? *at.energy : 0;
  const std::size_t at_rho = continuity ? *at.density : 0;
  scatter_add(n, dydt.data(), scratch, [&](std::size_t begin, std::size_t end, std::span<double> out) {
    double* const a = out.data() + at_v;
    if (vector_rows<K>(c)) return detail::pressure_avx2(w, c, y, p, begin, end, a, thermal ? out.data() + at_e : nullptr, continuity ? out.data() + at_rho : nullptr);
    for_kernel_pairs(w, c, y, begin, end, [&](std::size_t i, std::size_t j, const Vec<D>& r, double f) {
      const Vec<D> g = -f * r;  // grad_i w_ij
      const Vec<D> Pg = (p[i] + p[j]) * g;
      const double mi = mass(i), mj = mass(j);
      for (int k = 0; k < D; ++k) {
        a[D * i + std::size_t(k)] += mj * -Pg[k];
        a[D * j + std::size_t(k)] += -mi * -Pg[k];
      }
      if (thermal || continuity) {
        const Vec<D> vij = v.col(Eigen::Index(i)) - v.col(Eigen::Index(j));
        if (thermal) {
          const double work = 0.5 * vij.dot(Pg);
          out[at_e + i] += mj * work;
          out[at_e + j] += mi * work;
        }
        if (continuity) {
          const double drho = vij.dot(g);
          out[at_rho + i] += mj * drho;
          out[at_rho + j] += mi * drho;
        }
      }
    });
  }, c.neighbours->row_starts());
}

}  // namespace spam::sph
