#pragma once
// Output writers of spam-run: VTK frames (.vtp in a .pvd collection), thermo.csv, run.json.
// Every file is written atomically: to a temporary name in the same directory, then renamed, so
// that a reader (or a crash) never sees a half-written file.
#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include <stdexcept>

namespace spam::app {

/// A file that could not be written (no space, no directory, no permission): the message names
/// the file and the reason. spam-run stops on it with exit status 3; the files written before it
/// stay whole, since each went through a temporary file and a rename.
///
/// A test hook injects the failure: with SPAM_FAULT_WRITE=NAME (or NAME@K), the first (or K-th)
/// write of a file whose name contains NAME fails as a full disk would.
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Writes `content` to `path` through a temporary file and a rename.
void write_atomically(const std::filesystem::path& path, const std::string& content);
/// The same with the content written by `write` to the temporary file's stream.
void write_atomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write);
/// Removes the temporary files (`.NAME.tmpPID`) that a killed run left in `dir`; returns how many.
int remove_temporaries(const std::filesystem::path& dir);

/// A named per-particle array: `components` values per particle, particle-major.
struct PointArray {
  std::string name;
  int components = 1;
  std::vector<double> values;
};

/// One frame of particles as VTK sees it: positions padded to 3D, integer id and group, and every
/// per-particle field as a named array (the name is the VTK array name).
struct Frame {
  double time = 0.0;
  std::uint64_t step = 0;
  std::vector<double> points;  ///< 3 per particle
  std::vector<std::int64_t> id;
  std::vector<std::int32_t> group;
  std::vector<std::string> group_names;  ///< by group index (field data "group_names")
  std::vector<PointArray> arrays;
  std::array<double, 3> lo{}, hi{};  ///< the box (unused axes [-0.5, 0.5]), for the extended XYZ's Lattice
  std::array<bool, 3> periodic{};
};

/// Binary, zlib-compressed VTK XML PolyData, one vertex cell per particle.
void write_vtp(const std::filesystem::path& path, const Frame& frame);
/// Extended XYZ (as ASE and OVITO read it): the count, a comment line with Lattice, Origin, pbc,
/// Time and Properties (species = the group's name, pos, id, then every array), a row a particle.
void write_xyz(const std::filesystem::path& path, const Frame& frame);
/// Reads a .vtp written by write_vtp back (used by the round-trip test and postproc).
Frame read_vtp(const std::filesystem::path& path);

/// Grid fields as VTK sees them: an image of n[0] x n[1] x n[2] points (padded to 3D) with named
/// point arrays.
struct ImageFrame {
  double time = 0.0;
  std::array<std::size_t, 3> n{1, 1, 1};
  std::array<double, 3> origin{}, spacing{1, 1, 1};
  std::vector<PointArray> arrays;
};

/// Binary, zlib-compressed VTK XML ImageData.
void write_vti(const std::filesystem::path& path, const ImageFrame& frame);

/// frames/<stem>_NNNNNN.<ext> plus the <stem>.pvd collection, rewritten after each frame.
class FrameSeries {
 public:
  FrameSeries(std::filesystem::path out_dir, std::string stem, std::string extension);
  /// Which files a particle frame makes: the .vtp and the collection (`vtk`, the default), an
  /// extended XYZ file of the same number (`xyz`), or neither (the frames are counted all the
  /// same, so that a checkpoint's entries mean the same whichever are written).
  void formats(bool vtk, bool xyz) { vtk_ = vtk, xyz_ = xyz; }
  void write(const Frame& frame);       ///< .vtp and/or .xyz
  /// One rank's piece of a frame of `ranks` (an MPI run): frames/STEM_NNNNNN_pR.vtp. Once
  /// `all_written` returns (every rank has written its piece), rank 0 writes the frame's
  /// .pvtp, which lists the pieces, and the collection, which lists the .pvtp: ParaView opens
  /// the frame as one dataset. With extended XYZ frames rank 0 passes the `gathered` frame (every
  /// rank's particles), which it writes as the frame's one .xyz file.
  void write_piece(const Frame& piece, int rank, int ranks, const std::function<void()>& all_written, const Frame* gathered = nullptr);
  void write(const ImageFrame& frame);  ///< .vti
  std::size_t count() const { return entries_.size(); }
  /// The collection's entries (time, file name relative to the output directory).
  const std::vector<std::pair<double, std::string>>& entries() const { return entries_; }
  /// Goes on from a checkpoint: takes its entries (each must be the name this series gives that
  /// position, or its .pvtp: a frame of a decomposed run), and with `tidy` rewrites the .pvd and
  /// removes this series' frame files past the last entry (pieces and .pvtp too), so that frames
  /// written after the checkpoint are neither listed twice nor left behind. (Under mpirun rank 0
  /// tidies; the other ranks only take the entries, to name their pieces.)
  void restore(std::vector<std::pair<double, std::string>> entries, bool tidy = true);

 private:
  std::string name(std::size_t index) const;
  void add(double time, const std::string& name);
  void write_collection() const;

  std::filesystem::path dir_;
  std::string stem_, extension_;
  bool vtk_ = true, xyz_ = false;
  std::vector<std::pair<double, std::string>> entries_;  // time, relative file name
};

/// thermo.csv: a header row, then one row per thermo sample. Kept in memory and flushed
/// atomically (at frames, every few seconds of wall time, and at the end).
class ThermoTable {
 public:
  ThermoTable(std::filesystem::path file, std::vector<std::string> columns);
  void add(const std::vector<double>& row, std::uint64_t step);
  void flush() const;
  /// Everything written so far, header included (a checkpoint keeps it).
  const std::string& text() const { return text_; }
  /// Goes on from a checkpoint's text, which must start with this table's header row.
  void restore(std::string text);

 private:
  std::filesystem::path file_;
  std::string text_;
  std::size_t columns_;
};

/// A small JSON object writer for run.json (strings, numbers, nested objects).
class JsonObject {
 public:
  JsonObject& add(const std::string& key, const std::string& value);
  JsonObject& add(const std::string& key, const char* value) { return add(key, std::string(value)); }
  JsonObject& add(const std::string& key, double value);
  JsonObject& add(const std::string& key, std::uint64_t value);
  JsonObject& add(const std::string& key, int value) { return add(key, std::uint64_t(value)); }
  JsonObject& add(const std::string& key, const JsonObject& value);
  std::string str(int indent = 0) const;

 private:
  std::vector<std::pair<std::string, std::string>> items_;  // key, encoded value
};

std::string json_escape(const std::string& s);

}  // namespace spam::app
