#pragma once
// The summation density (the paper's Eq. 30a), self term and mirror images included:
//   rho_i = m_i w(0) + sum_j m_j w(r_ij) + sum_j' m_j w(r_ij'),
// over the shared half neighbour list, on the vector path where the kernel allows it
// (pairs.hpp: a row's partners four at a time). The continuity density (Eq. 31b), the other
// choice, is a state field whose rate the motion loop sums.
#include <cmath>
#include <span>
#include <vector>

#include "spam/core/parallel.hpp"
#include "spam/sph/mirrors.hpp"
#include "spam/sph/pairs.hpp"

namespace spam::sph {

namespace detail {
// The pair sums of the rows [begin, end) on the vector path, added into rho.
template <int D, class K>
SPAM_TARGET_AVX2 [[gnu::flatten]] void density_avx2(const K& kernel, const Context<D>& c, const State<D>& y, std::size_t begin, std::size_t end,
                                                     double* __restrict rho) {
  if constexpr (VectorKernel<K>) {
    using simd::Double4;
    const double* const own = c.particles.mass.empty() ? nullptr : c.particles.mass.data();
    const double m = c.mass, h = kernel.range(), h2 = h * h;
    const K w = kernel;
    double mi = m, si = 0.0;  // i's mass; its sums over the partners in lanes and one by one
    Double4 sum = {};
    walk_rows_by_four<D>(
        *c.neighbours, y.x().data(), begin, end,
        [&](std::size_t i) {
          mi = own ? own[i] : m;
          si = 0.0;
          sum = Double4{};
        },
        [&](const std::size_t (&j)[4], const Double4 (&)[D], const Double4& r2) {
          const Double4 wij = r2 < h2 ? w.value_within(simd::sqrt(r2)) : Double4{};
          sum += four_masses(own, m, j) * wij;
          for (int l = 0; l < 4; ++l) rho[j[l]] += mi * wij[l];
        },
        [&](std::size_t j, const double (&)[D], double r2) {
          if (r2 >= h2) return;
          const double wij = w.value_within(std::sqrt(r2));
          si += (own ? own[j] : m) * wij;
          rho[j] += mi * wij;
        },
        [&](std::size_t i) { rho[i] += simd::sum(sum) + si; });
  }
}
}  // namespace detail

/// Summation density at every particle into rho, with the images of the mirrors.
template <int D, class K>
void summation_density(const K& w, const Mirrors<D>& mirrors, const Context<D>& c, const State<D>& y, std::vector<double>& rho,
                       ScatterScratch& scratch) {
  const auto mass = masses(c);
  rho.assign(y.particles(), 0.0);
  for (std::size_t i = 0; i < c.owned_count(); ++i) rho[i] = mass(i) * w.value(0.0);
  scatter_add(y.particles(), std::span<double>(rho), scratch, [&](std::size_t begin, std::size_t end, std::span<double> out) {
    if (vector_rows<K>(c)) {
      detail::density_avx2(w, c, y, begin, end, out.data());
    } else {
      for_pairs_within(c, y, w.range(), begin, end, [&](std::size_t i, std::size_t j, const Vec<D>&, double r2) {
        const double wij = w.value(std::sqrt(r2));
        out[i] += mass(j) * wij;
        out[j] += mass(i) * wij;
      });
    }
    for_images(w, mirrors, c, y, begin, end, [&](std::size_t i, std::size_t j, const auto&, const Vec<D>& r, double) { out[i] += mass(j) * w.value(r.norm()); });
  }, c.neighbours->row_starts(), 1);  // rows (and images) write to i and j > i
  complete_pair_sums(c, std::span<double>(rho), 1);
}

}  // namespace spam::sph
