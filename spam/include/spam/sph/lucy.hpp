#pragma once
// Lucy's weight function (L. B. Lucy, Astron. J. 82, 1013 (1977); the paper's Eq. 18):
//   w(r < h) = C_D (1 + 3 q)(1 - q)^3 = C_D [1 - 6 q^2 + 8 q^3 - 3 q^4],   q = r / h,
// the simplest polynomial with its maximum at r = 0 that vanishes at r = h with two vanishing
// derivatives. C_D normalises it in D dimensions (Eqs. 19, 38): C_1 = 5 / (4 h),
// C_2 = 5 / (pi h^2), C_3 = 105 / (16 pi h^3). Used as the SPAM weight and, for MD, as the pair
// potential of the ideal-gas free expansion (Sec. V).
#include <numbers>
#include <string_view>

namespace spam::sph {

template <int D>
class Lucy {
 public:
  explicit Lucy(double h) : h_(h), c_(normalisation(h)) {}

  static constexpr double normalisation(double h) {
    if constexpr (D == 1) return 5.0 / (4.0 * h);
    if constexpr (D == 2) return 5.0 / (std::numbers::pi * h * h);
    return 105.0 / (16.0 * std::numbers::pi * h * h * h);
  }

  static constexpr std::string_view name() { return "lucy"; }
  double range() const { return h_; }

  /// w(r).
  double value(double r) const { return r >= h_ ? 0.0 : value_within(r); }
  /// w(r) for r <= h, without the test: r a double or a simd::Double4 of four (the vector pair
  /// loops, which zero what lies beyond h by a select).
  template <class T>
  [[gnu::always_inline]] T value_within(T r) const {
    const T q = r / h_, s = 1.0 - q;
    return c_ * (1.0 + 3.0 * q) * s * s * s;
  }
  /// dw/dr = -12 C_D q (1 - q)^2 / h.
  double derivative(double r) const {
    if (r >= h_) return 0.0;
    const double q = r / h_, s = 1.0 - q;
    return -12.0 * c_ * q * s * s / h_;
  }
  /// -(dw/dr) / r = 12 C_D (1 - q)^2 / h^2: the radial factor of -grad w, finite at r = 0.
  double minus_derivative_over_r(double r) const { return r >= h_ ? 0.0 : minus_derivative_over_r_within(r); }
  /// The same for r <= h without the test (as value_within).
  template <class T>
  [[gnu::always_inline]] T minus_derivative_over_r_within(T r) const {
    const T s = 1.0 - r / h_;
    return 12.0 * c_ * s * s / (h_ * h_);
  }
  /// d^2 w / dr^2 = -12 C_D (1 - q)(1 - 3 q) / h^2.
  double second_derivative(double r) const {
    if (r >= h_) return 0.0;
    const double q = r / h_;
    return -12.0 * c_ * (1.0 - q) * (1.0 - 3.0 * q) / (h_ * h_);
  }

 private:
  double h_, c_;
};

}  // namespace spam::sph
