#pragma once
// Flat mirror walls (the case's `mirrors`, Mirror in model.hpp) as the pair loops use them: each
// particle j within h of a wall has an image j' = x_j - 2 (n.x_j - offset) n beyond it (Kum, Hoover
// & Hoover, Phys. Rev. E 68, 017701 (2003)), carrying the mirrored velocity, temperature and
// velocity gradient that make the wall's condition hold on average:
//   no-slip     v' = 2 u - v, grad v' = -R grad v;
//   free-slip   v' = v - 2 ((v - u).n) n, grad v' = R grad v R;
//   temperature T' = 2 T_w - T at a wall temperature T_w, else T' = T (no heat flux);
// R = I - 2 n n^T the reflection, n the unit normal into the fluid, u the wall's velocity.
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include "spam/core/term.hpp"
#include "spam/sph/model.hpp"

namespace spam::sph {

template <int D>
struct MirrorWall {
  using Tensor = Eigen::Matrix<double, D, D>;
  Vec<D> n = Vec<D>::Zero(), u = Vec<D>::Zero();
  double offset = 0.0;            ///< the wall is n.x = offset, n normalised
  Tensor R = Tensor::Identity();  ///< the reflection I - 2 n n^T
  bool no_slip = true;
  std::optional<double> temperature;

  MirrorWall() = default;
  explicit MirrorWall(const Mirror& mirror) {
    for (int a = 0; a < D; ++a) {
      n[a] = mirror.normal.at(std::size_t(a));
      u[a] = mirror.velocity.empty() ? 0.0 : mirror.velocity.at(std::size_t(a));
    }
    offset = mirror.offset / n.norm();
    n.normalize();
    R = Tensor::Identity() - 2.0 * n * n.transpose();
    no_slip = mirror.no_slip;
    temperature = mirror.temperature;
  }

  Vec<D> image_position(const Vec<D>& x) const { return x - 2.0 * (n.dot(x) - offset) * n; }
  Vec<D> image_velocity(const Vec<D>& v) const {
    if (no_slip) return 2.0 * u - v;
    return v - 2.0 * (v - u).dot(n) * n;
  }
  double image_temperature(double T) const { return temperature ? 2.0 * *temperature - T : T; }
  /// The image's velocity gradient: v'(x') = 2u - v(R x') for no-slip, R v(R x') for free slip.
  Tensor image_gradient(const Tensor& G) const { return no_slip ? Tensor(-R * G) : Tensor(R * G * R); }
};

/// f(i, j, wall, r = x_i - x_j', -(dw/dr)/r) for every image j' of a particle j (i itself
/// included) closer than the kernel range h to i, for the particles i in [begin, end) and their
/// listed neighbours j > i (the chunks of a partition of the particles visit every image once).
/// An image is never nearer to i than j itself, so i's listed neighbours (both ways), and i, are
/// the only candidates. Images of images (corners of two walls) are not made.
template <int D, class K, class F>
void for_images(const K& w, const std::vector<MirrorWall<D>>& walls, const Context<D>& c, const State<D>& y, std::size_t begin, std::size_t end,
                F&& f) {
  if (walls.empty()) return;
  const auto x = y.x();
  const double h = w.range(), h2 = h * h;
  const auto visit = [&](std::size_t i, std::size_t j) {
    for (const MirrorWall<D>& wall : walls) {
      const Vec<D> xj = x.col(Eigen::Index(j));
      if (wall.n.dot(xj) - wall.offset >= h) continue;  // its image is at least h from the fluid
      const Vec<D> r = c.box.minimum_image(Vec<D>(x.col(Eigen::Index(i)) - wall.image_position(xj)));
      const double r2 = r.squaredNorm();
      if (r2 < h2) f(i, j, wall, r, w.minus_derivative_over_r(std::sqrt(r2)));
    }
  };
  for (std::size_t i = begin; i < end; ++i) {
    visit(i, i);
    for (const std::uint32_t j : c.neighbours->neighbours(i)) {
      visit(i, j);
      visit(j, i);
    }
  }
}

/// The same over every particle.
template <int D, class K, class F>
void for_images(const K& w, const std::vector<MirrorWall<D>>& walls, const Context<D>& c, const State<D>& y, F&& f) {
  for_images(w, walls, c, y, 0, y.particles(), std::forward<F>(f));
}

}  // namespace spam::sph
