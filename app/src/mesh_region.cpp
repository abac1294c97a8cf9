#include "mesh_region.hpp"

#include <filesystem>
#include <stdexcept>
#include <utility>
#include <vector>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/IO/polygon_mesh_io.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/triangulate_faces.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/boost/graph/helpers.h>
#include <fmt/format.h>

namespace spam::app {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Mesh = CGAL::Surface_mesh<K::Point_3>;
namespace PMP = CGAL::Polygon_mesh_processing;

// Inside tests by CGAL's Side_of_triangle_mesh (ray shooting on an AABB tree of the faces):
// points on the surface count as inside, as for every region.
class MeshRegion final : public Region<3> {
 public:
  explicit MeshRegion(Mesh mesh) : mesh_(std::move(mesh)), side_(mesh_) {
    for (const auto v : mesh_.vertices()) {
      const auto& p = mesh_.point(v);
      const Vec<3> x(p.x(), p.y(), p.z());
      b_.include({x, x});
    }
  }
  bool contains(const Vec<3>& x) const override {
    if (!(x.array() >= b_.lo.array()).all() || !(x.array() <= b_.hi.array()).all()) return false;
    return side_(K::Point_3(x[0], x[1], x[2])) != CGAL::ON_UNBOUNDED_SIDE;
  }
  Bounds<3> bounds() const override { return b_; }

 private:
  Mesh mesh_;
  CGAL::Side_of_triangle_mesh<Mesh, K> side_;
  Bounds<3> b_;
};

}  // namespace

std::unique_ptr<const Region<3>> mesh_region(const std::string& path, double scale, const Vec<3>& offset) {
  if (!std::filesystem::is_regular_file(path)) throw std::runtime_error(fmt::format("{}: no such file", path));
  Mesh mesh;
  if (!PMP::IO::read_polygon_mesh(path, mesh) || mesh.is_empty())
    throw std::runtime_error(fmt::format("{}: not a readable polygon mesh (STL, OBJ, OFF or PLY; with faces that orient into a surface)", path));
  if (!CGAL::is_triangle_mesh(mesh) && !PMP::triangulate_faces(mesh))
    throw std::runtime_error(fmt::format("{}: some faces (polygons of more than three sides) could not be cut into triangles", path));
  for (const auto h : mesh.halfedges()) {
    if (!mesh.is_border(h)) continue;
    const auto& a = mesh.point(mesh.source(h));
    const auto& b = mesh.point(mesh.target(h));
    throw std::runtime_error(fmt::format("{}: the mesh is not closed: the edge from ({}, {}, {}) to ({}, {}, {}) borders one face only", path, a.x(),
                                         a.y(), a.z(), b.x(), b.y(), b.z()));
  }
  std::vector<std::pair<Mesh::Face_index, Mesh::Face_index>> crossing;
  PMP::self_intersections(mesh, std::back_inserter(crossing));
  if (!crossing.empty())
    throw std::runtime_error(fmt::format("{}: the mesh intersects itself: {} pairs of faces cross (faces {} and {}, counting from 0, the first)", path,
                                         crossing.size(), std::size_t(crossing[0].first), std::size_t(crossing[0].second)));
  for (const auto v : mesh.vertices()) {
    const auto& p = mesh.point(v);
    mesh.point(v) = K::Point_3(scale * p.x() + offset[0], scale * p.y() + offset[1], scale * p.z() + offset[2]);
  }
  return std::make_unique<MeshRegion>(std::move(mesh));
}

}  // namespace spam::app
