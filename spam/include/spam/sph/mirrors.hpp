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
#include <cmath>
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

/// One kind of image: the reflection in one wall, or in two or three walls at right angles to
/// each other (a corner image), applied in the order of `walls`.
template <int D>
struct MirrorImage {
  using Tensor = Eigen::Matrix<double, D, D>;
  std::vector<MirrorWall<D>> walls;
  std::vector<std::size_t> index;  ///< the walls' indices among the model's mirrors
  Tensor R = Tensor::Identity();   ///< the product of the reflections
  bool heated = false;             ///< some wall of it has a temperature

  MirrorImage(std::vector<MirrorWall<D>> w, std::vector<std::size_t> k) : walls(std::move(w)), index(std::move(k)) {
    R = walls.front().R;
    for (std::size_t a = 1; a < walls.size(); ++a) R = walls[a].R * R;
    for (const MirrorWall<D>& wall : walls) heated = heated || bool(wall.temperature);
  }
  /// Whether x is closer than h to every wall of the image (else its image is at least h away).
  bool near(const Vec<D>& x, double h) const {
    for (const MirrorWall<D>& wall : walls)
      if (wall.n.dot(x) - wall.offset >= h) return false;
    return true;
  }
  Vec<D> position(const Vec<D>& x) const {
    Vec<D> p = walls.front().image_position(x);
    for (std::size_t a = 1; a < walls.size(); ++a) p = walls[a].image_position(p);
    return p;
  }
  Vec<D> velocity(const Vec<D>& v) const {
    Vec<D> u = walls.front().image_velocity(v);
    for (std::size_t a = 1; a < walls.size(); ++a) u = walls[a].image_velocity(u);
    return u;
  }
  double temperature(double T) const {
    for (const MirrorWall<D>& wall : walls) T = wall.image_temperature(T);
    return T;
  }
  Tensor gradient(const Tensor& G) const {
    Tensor g = walls.front().image_gradient(G);
    for (std::size_t a = 1; a < walls.size(); ++a) g = walls[a].image_gradient(g);
    return g;
  }
  /// (p' - p_j) / rho_j under the field g: the hydrostatic head of the image's depth beyond the
  /// walls, sum_k 2 d_k (-g.n_k).
  double head(const Vec<D>& x, const Vec<D>& g) const {
    double s = 0.0;
    for (const MirrorWall<D>& wall : walls) s += 2.0 * (wall.n.dot(x) - wall.offset) * -g.dot(wall.n);
    return s;
  }
};

/// The images of a set of walls: one per wall, in order, then one per set of two (and in 3D
/// three) walls at right angles to each other.
template <int D>
std::vector<MirrorImage<D>> mirror_images(const std::vector<MirrorWall<D>>& walls) {
  std::vector<MirrorImage<D>> out;
  for (std::size_t a = 0; a < walls.size(); ++a) out.emplace_back(std::vector<MirrorWall<D>>{walls[a]}, std::vector<std::size_t>{a});
  const auto square = [&](std::size_t a, std::size_t b) { return std::abs(walls[a].n.dot(walls[b].n)) < 1e-12; };
  for (std::size_t a = 0; a < walls.size(); ++a)
    for (std::size_t b = a + 1; b < walls.size(); ++b) {
      if (!square(a, b)) continue;
      out.emplace_back(std::vector<MirrorWall<D>>{walls[a], walls[b]}, std::vector<std::size_t>{a, b});
      for (std::size_t c = b + 1; D == 3 && c < walls.size(); ++c)
        if (square(a, c) && square(b, c))
          out.emplace_back(std::vector<MirrorWall<D>>{walls[a], walls[b], walls[c]}, std::vector<std::size_t>{a, b, c});
    }
  return out;
}

/// f(i, j, image, r = x_i - x_j', -(dw/dr)/r) for every image j' of a particle j (i itself
/// included) closer than the kernel range h to i, for the particles i in [begin, end) and their
/// listed neighbours j > i (the chunks of a partition of the particles visit every image once).
/// An image is never nearer to i than j itself, so i's listed neighbours (both ways), and i, are
/// the only candidates.
template <int D, class K, class F>
void for_images(const K& w, const std::vector<MirrorImage<D>>& images, const Context<D>& c, const State<D>& y, std::size_t begin, std::size_t end,
                F&& f) {
  if (images.empty()) return;
  const auto x = y.x();
  const double h = w.range(), h2 = h * h;
  const auto visit = [&](std::size_t i, std::size_t j) {
    for (const MirrorImage<D>& image : images) {
      const Vec<D> xj = x.col(Eigen::Index(j));
      if (!image.near(xj, h)) continue;
      const Vec<D> r = c.box.minimum_image(Vec<D>(x.col(Eigen::Index(i)) - image.position(xj)));
      const double r2 = r.squaredNorm();
      if (r2 < h2) f(i, j, image, r, w.minus_derivative_over_r(std::sqrt(r2)));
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
void for_images(const K& w, const std::vector<MirrorImage<D>>& images, const Context<D>& c, const State<D>& y, F&& f) {
  for_images(w, images, c, y, 0, y.particles(), std::forward<F>(f));
}

}  // namespace spam::sph
