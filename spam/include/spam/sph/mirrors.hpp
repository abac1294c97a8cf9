#pragma once
// Flat mirror walls (the case's `mirrors`, Mirror in model.hpp) as the pair loops use them: each
// particle j within h of a wall has an image j' = x_j - 2 (n.x_j - offset) n beyond it (Kum, Hoover
// & Hoover, Phys. Rev. E 68, 017701 (2003)), carrying the mirrored velocity, temperature and
// velocity gradient that make the wall's condition hold on average:
//   no-slip     v' = 2 u - v, grad v' = -R grad v;
//   free-slip   v' = v - 2 ((v - u).n) n, grad v' = R grad v R;
//   temperature T' = 2 T_w - T at a wall temperature T_w, else T' = T (no heat flux);
// R = I - 2 n n^T the reflection, n the unit normal into the fluid, u the wall's velocity.
// Where two walls meet at a right angle (three in 3D), a particle within h of both also has the
// image of its image in the other (a corner image: the reflection in both), so that a corner
// sees a full neighbourhood as a flat wall does; its velocity, temperature and gradient are
// mirrored in each wall in turn, in the order the case lists the walls (for walls at rest the
// order does not matter). Walls meeting at other angles get no corner images: they should meet
// more than 2h from any particle.
//
// Under gravity g an image's pressure is that of its depth beyond the wall (Adami, Hu & Adams,
// J. Comput. Phys. 231, 7057 (2012), Eq. 27, here for a mirror): p' = p_j + rho_j g.(x_j - x_j'),
// 2 rho_j d_k (-g.n_k) summed over the walls k of the image, d_k = n_k.x_j - offset_k, so that the
// wall holds a hydrostatic column; images at a wall temperature take the pressure of their
// mirrored temperature instead (fluid.hpp).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <span>
#include <optional>
#include <utility>
#include <vector>

#include "spam/core/term.hpp"
#include "spam/sph/model.hpp"

namespace spam::sph {

/// One wall, and the image in it (the interface MirrorImage shares: the pair loops take either).
template <int D>
struct MirrorWall {
  using Tensor = Eigen::Matrix<double, D, D>;
  Vec<D> n = Vec<D>::Zero(), u = Vec<D>::Zero();
  double offset = 0.0;            ///< the wall is n.x = offset, n normalised
  Tensor R = Tensor::Identity();  ///< the reflection I - 2 n n^T
  bool no_slip = true;
  std::optional<double> wall_temperature;
  std::size_t index = 0;          ///< its index among the model's mirrors

  MirrorWall() = default;
  MirrorWall(const Mirror& mirror, std::size_t k) : index(k) {
    for (int a = 0; a < D; ++a) {
      n[a] = mirror.normal.at(std::size_t(a));
      u[a] = mirror.velocity.empty() ? 0.0 : mirror.velocity.at(std::size_t(a));
    }
    offset = mirror.offset / n.norm();
    n.normalize();
    R = Tensor::Identity() - 2.0 * n * n.transpose();
    no_slip = mirror.no_slip;
    wall_temperature = mirror.temperature;
  }

  bool heated() const { return bool(wall_temperature); }
  std::size_t count() const { return 1; }
  std::span<const std::size_t> indices() const { return std::span<const std::size_t>(&index, 1); }
  /// Whether x is closer than h to the wall (else its image is at least h away).
  bool near(const Vec<D>& x, double h) const { return n.dot(x) - offset < h; }
  Vec<D> position(const Vec<D>& x) const { return x - 2.0 * (n.dot(x) - offset) * n; }
  Vec<D> velocity(const Vec<D>& v) const {
    if (no_slip) return 2.0 * u - v;
    return v - 2.0 * (v - u).dot(n) * n;
  }
  double temperature(double T) const { return wall_temperature ? 2.0 * *wall_temperature - T : T; }
  /// The image's velocity gradient: v'(x') = 2u - v(R x') for no-slip, R v(R x') for free slip.
  Tensor gradient(const Tensor& G) const { return no_slip ? Tensor(-R * G) : Tensor(R * G * R); }
  /// (p' - p_j) / rho_j under the field g: the hydrostatic head of the image's depth beyond the
  /// wall, 2 d (-g.n), d = n.x - offset.
  double head(const Vec<D>& x, const Vec<D>& g) const { return 2.0 * (n.dot(x) - offset) * -g.dot(n); }
};

/// One kind of image: the reflection in one wall, or in two or three walls at right angles to
/// each other (a corner image), applied in the order of `walls`.
template <int D>
struct MirrorImage {
  using Tensor = Eigen::Matrix<double, D, D>;
  std::array<MirrorWall<D>, D> walls{};   ///< the first n_ are the image's
  std::array<std::size_t, D> index{};     ///< their indices among the model's mirrors
  Tensor R = Tensor::Identity();          ///< the product of the reflections

  /// The image in the walls `k` (two or three, at right angles) of `all`.
  MirrorImage(const std::vector<MirrorWall<D>>& all, std::initializer_list<std::size_t> k) {
    for (const std::size_t a : k) walls[n_] = all[a], index[n_++] = a;
    R = walls[0].R;
    for (std::size_t a = 1; a < n_; ++a) R = walls[a].R * R;
    for (std::size_t a = 0; a < n_; ++a) heated_ = heated_ || walls[a].heated(), moving_ = moving_ || walls[a].u != Vec<D>::Zero();
  }
  bool heated() const { return heated_; }  ///< some wall of it has a temperature
  std::size_t count() const { return n_; }
  std::span<const std::size_t> indices() const { return std::span<const std::size_t>(index).first(n_); }
  bool near(const Vec<D>& x, double h) const {
    for (std::size_t a = 0; a < n_; ++a)
      if (!walls[a].near(x, h)) return false;
    return true;
  }
  Vec<D> position(const Vec<D>& x) const { return apply(x, [](const MirrorWall<D>& w, const Vec<D>& y) { return w.position(y); }); }
  /// The reflections of walls at rest commute. Where a wall moves they do not: a no-slip lid at
  /// u over a side wall at rest gives 2u + v one way round and v - 2u the other (the corner holds
  /// both u and 0). The image then takes the mean over the orders, the same whichever order the
  /// case lists its walls in (for a lid over a side wall, v).
  Vec<D> velocity(const Vec<D>& v) const {
    const auto f = [](const MirrorWall<D>& w, const Vec<D>& y) { return w.velocity(y); };
    if (!moving_) return apply(v, f);
    std::array<std::size_t, D> order{};
    for (std::size_t a = 0; a < n_; ++a) order[a] = a;
    Vec<D> sum = Vec<D>::Zero();
    int orders = 0;
    do {
      Vec<D> y = v;
      for (std::size_t a = 0; a < n_; ++a) y = f(walls[order[a]], y);
      sum += y, ++orders;
    } while (std::next_permutation(order.begin(), order.begin() + long(n_)));
    return sum / double(orders);
  }
  double temperature(double T) const { return apply(T, [](const MirrorWall<D>& w, double y) { return w.temperature(y); }); }
  Tensor gradient(const Tensor& G) const { return apply(G, [](const MirrorWall<D>& w, const Tensor& y) { return w.gradient(y); }); }
  /// The heads of its walls summed: each reflection takes the image deeper by its own depth.
  double head(const Vec<D>& x, const Vec<D>& g) const {
    double s = 0.0;
    for (std::size_t a = 0; a < n_; ++a) s += walls[a].head(x, g);
    return s;
  }

 private:
  // f of each wall in turn, applied to x.
  template <class T, class F>
  T apply(T x, F&& f) const {
    for (std::size_t a = 0; a < n_; ++a) x = f(walls[a], x);
    return x;
  }
  std::size_t n_ = 0;
  bool heated_ = false, moving_ = false;  // some wall has a temperature; some wall moves
};

/// A model's mirrors: the walls, and the corner images where walls meet at right angles.
template <int D>
struct Mirrors {
  std::vector<MirrorWall<D>> walls;
  std::vector<MirrorImage<D>> corners;
  bool empty() const { return walls.empty(); }
};

/// The walls of the case's mirrors, in order, and a corner image for every two (and in 3D three)
/// of them at right angles to each other.
template <int D>
Mirrors<D> make_mirrors(const std::vector<Mirror>& mirrors) {
  Mirrors<D> out;
  for (std::size_t k = 0; k < mirrors.size(); ++k) out.walls.emplace_back(mirrors[k], k);
  const std::vector<MirrorWall<D>>& walls = out.walls;
  const auto square = [&](std::size_t a, std::size_t b) { return std::abs(walls[a].n.dot(walls[b].n)) < 1e-12; };
  for (std::size_t a = 0; a < walls.size(); ++a)
    for (std::size_t b = a + 1; b < walls.size(); ++b) {
      if (!square(a, b)) continue;
      if constexpr (D >= 2) out.corners.emplace_back(walls, std::initializer_list<std::size_t>{a, b});
      if constexpr (D == 3)
        for (std::size_t c = b + 1; c < walls.size(); ++c)
          if (square(a, c) && square(b, c)) out.corners.emplace_back(walls, std::initializer_list<std::size_t>{a, b, c});
    }
  return out;
}

/// f(i, j, image, r = x_i - x_j', -(dw/dr)/r) for every image j' of a particle j (i itself
/// included) closer than the kernel range h to i, for the particles i in [begin, end) and their
/// listed neighbours j > i (the chunks of a partition of the particles visit every image once):
/// image a MirrorWall (j's image in one wall), then a MirrorImage (a corner's), so f takes either
/// (`const auto&`). An image is never nearer to i than j itself, so i's listed neighbours (both
/// ways), and i, are the only candidates.
template <int D, class K, class F>
void for_images(const K& w, const Mirrors<D>& mirrors, const Context<D>& c, const State<D>& y, std::size_t begin, std::size_t end, F&& f) {
  if (mirrors.empty()) return;
  const auto x = y.x();
  const double h = w.range(), h2 = h * h;
  // Whether each particle has an image within reach of the fluid: most have none, and their
  // pairs are passed over on one load. The others are visited as before, in the same order, so
  // the sums are the same.
  const std::size_t n = y.particles();
  std::vector<char> reach(n);
  for (std::size_t j = 0; j < n; ++j) {
    const Vec<D> xj = x.col(Eigen::Index(j));
    reach[j] = std::any_of(mirrors.walls.begin(), mirrors.walls.end(), [&](const MirrorWall<D>& wall) { return wall.near(xj, h); });
  }
  const auto one = [&](std::size_t i, std::size_t j, const auto& image) {
    const Vec<D> xj = x.col(Eigen::Index(j));
    if (!image.near(xj, h)) return;
    const Vec<D> r = c.box.minimum_image(Vec<D>(x.col(Eigen::Index(i)) - image.position(xj)));
    const double r2 = r.squaredNorm();
    if (r2 < h2) f(i, j, image, r, w.minus_derivative_over_r(std::sqrt(r2)));
  };
  const auto visit = [&](std::size_t i, std::size_t j) {
    if (!reach[j]) return;  // (a corner's image is near only where its walls are)
    for (const MirrorWall<D>& wall : mirrors.walls) one(i, j, wall);
    for (const MirrorImage<D>& corner : mirrors.corners) one(i, j, corner);
  };
  for (std::size_t i = begin; i < end; ++i) {
    if (i < c.owned_count()) visit(i, i);  // (a ghost's own images are its owner's to visit)
    for (const std::uint32_t j : c.neighbours->neighbours(i)) {
      visit(i, j);
      visit(j, i);
    }
  }
}

/// The same over every particle.
template <int D, class K, class F>
void for_images(const K& w, const Mirrors<D>& mirrors, const Context<D>& c, const State<D>& y, F&& f) {
  for_images(w, mirrors, c, y, 0, y.particles(), std::forward<F>(f));
}

}  // namespace spam::sph
