#pragma once
// A region of 3D space bounded by a closed triangle mesh read from a file (STL, OBJ, OFF, PLY),
// for filling with particles. Compiled apart (mesh_region.cpp), so that CGAL stays out of the
// case loader's heavy compilation.
#include <memory>
#include <string>

#include "spam/core/regions.hpp"

namespace spam::app {

/// The mesh in `path`, its vertices scaled by `scale` and then shifted by `offset`. Throws
/// std::runtime_error saying why a mesh cannot bound a region: unreadable, faces that cannot be
/// cut into triangles (polygons are triangulated), not closed (a border edge), or
/// self-intersecting (a pair of faces that cross).
std::unique_ptr<const Region<3>> mesh_region(const std::string& path, double scale, const Vec<3>& offset);

}  // namespace spam::app
