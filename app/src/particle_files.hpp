#pragma once
// Particles read from files: CSV with a header naming its columns, VTK PolyData (.vtp: a spam
// frame or anything ParaView writes; a .pvd collection stands for its last frame), and LAMMPS
// data files (atoms, velocities, masses by type; the box). Compiled apart (particle_files.cpp).
#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace spam::app {

/// What a file says of its particles, in 3D (a 2D or 1D case takes the leading coordinates and
/// checks that the others are zero).
struct ParticleFile {
  std::vector<std::array<double, 3>> x;
  std::vector<std::array<double, 3>> v;  ///< empty: not given
  std::vector<double> mass;              ///< empty: not given
  std::vector<std::string> group;        ///< one name a particle; empty: not given
  /// Other per-particle columns by name (a spam state field such as energy or density, or a
  /// quantity of the writer's own); `strict`: the file meant them (CSV columns), so a name
  /// that no term carries is an error, where a frame's derived arrays (pressure) are ignored.
  std::vector<std::pair<std::string, std::vector<double>>> fields;
  bool strict = false;
  std::optional<std::array<std::array<double, 2>, 3>> box;  ///< LAMMPS: lo and hi per axis
};

/// Reads `path` as `format` ("csv", "vtp", "pvd" or "lammps"). Throws std::runtime_error
/// naming the file, and the line where there is one, and what was expected.
ParticleFile read_particle_file(const std::filesystem::path& path, const std::string& format);

/// The format a file's name suggests: .csv, .vtp, .pvd, and LAMMPS's data.* or *.data / *.lmp;
/// empty if none.
std::string format_of(const std::filesystem::path& path);

}  // namespace spam::app
