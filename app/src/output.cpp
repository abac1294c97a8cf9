#include "spam/app/output.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>
#include <unistd.h>

#include "spam/core/archive.hpp"

#include <vtkCellArray.h>
#include <vtkDoubleArray.h>
#include <vtkImageData.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkFieldData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkStringArray.h>
#include <vtkTypeInt64Array.h>
#include <vtkXMLPolyDataReader.h>
#include <vtkXMLImageDataWriter.h>
#include <vtkXMLPolyDataWriter.h>

namespace spam::app {

namespace fs = std::filesystem;

namespace {
fs::path temporary_for(const fs::path& path) {
  return path.parent_path() / fmt::format(".{}.tmp{}", path.filename().string(), ::getpid());
}
// Whether `name` is one temporary_for makes: a dot, the file's name, ".tmp" and digits.
bool is_temporary(const std::string& name) {
  const auto tmp = name.rfind(".tmp");
  if (name.size() < 2 || name[0] != '.' || tmp == std::string::npos || tmp < 2 || tmp + 4 == name.size()) return false;
  return name.find_first_not_of("0123456789", tmp + 4) == std::string::npos;
}
// SPAM_FAULT_WRITE=NAME[@K]: whether this write of `path` is the one to fail.
bool injected_fault(const fs::path& path) {
  static const std::pair<std::string, long> spec = [] {
    const char* v = std::getenv("SPAM_FAULT_WRITE");
    if (!v || !*v) return std::pair<std::string, long>{};
    const std::string s(v);
    const auto at = s.rfind('@');
    if (at == std::string::npos) return std::pair<std::string, long>{s, 1};
    return std::pair<std::string, long>{s.substr(0, at), std::max(1L, std::atol(s.c_str() + at + 1))};
  }();
  static long seen = 0;
  return !spec.first.empty() && path.filename().string().find(spec.first) != std::string::npos && ++seen == spec.second;
}
[[noreturn]] void fail(const fs::path& tmp, const fs::path& path, const std::string& why) {
  std::error_code ignored;
  fs::remove(tmp, ignored);
  throw OutputError(fmt::format("{}: cannot write: {}", path.string(), why));
}
void publish(const fs::path& tmp, const fs::path& path) {
  if (injected_fault(path)) fail(tmp, path, "No space left on device (injected by SPAM_FAULT_WRITE)");
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) fail(tmp, path, ec.message());
}
// Adds named double arrays of n tuples to VTK point data.
void add_arrays(vtkPointData* data, const std::vector<PointArray>& arrays, vtkIdType n) {
  for (const PointArray& a : arrays) {
    vtkNew<vtkDoubleArray> arr;
    arr->SetName(a.name.c_str());
    arr->SetNumberOfComponents(a.components);
    arr->SetNumberOfTuples(n);
    for (std::size_t k = 0; k < a.values.size(); ++k) arr->SetValue(vtkIdType(k), a.values[k]);
    data->AddArray(arr);
  }
}

// The frame's time as ParaView's TimeValue field.
void add_time(vtkDataObject* object, double t) {
  vtkNew<vtkDoubleArray> time;
  time->SetName("TimeValue");
  time->InsertNextValue(t);
  object->GetFieldData()->AddArray(time);
}

// Writes `data` with a VTK XML writer, binary and zlib-compressed, through a temporary file.
template <class Writer>
void write_xml(const fs::path& path, vtkDataObject* data) {
  const fs::path tmp = temporary_for(path);
  vtkNew<Writer> w;
  w->SetFileName(tmp.c_str());
  w->SetInputData(data);
  w->SetDataModeToBinary();
  w->SetCompressorTypeToZLib();
  if (w->Write() != 1) fail(tmp, path, fmt::format("VTK could not write the file ({})", std::strerror(errno)));
  publish(tmp, path);
}
}  // namespace

int remove_temporaries(const fs::path& dir) {
  int removed = 0;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->is_regular_file(ec) && is_temporary(it->path().filename().string()) && fs::remove(it->path(), ec)) ++removed;
  }
  return removed;
}

void write_atomically(const fs::path& path, const std::string& content) {
  write_atomically(path, [&](std::ostream& out) { out << content; });
}

void write_atomically(const fs::path& path, const std::function<void(std::ostream&)>& write) {
  const fs::path tmp = temporary_for(path);
  {
    errno = 0;
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (out) write(out);
    out.flush();
    if (!out) {
      const std::string why = errno ? std::strerror(errno) : "the stream failed";
      out.close();
      fail(tmp, path, why);
    }
  }
  publish(tmp, path);
}

void write_vtp(const fs::path& path, const Frame& f) {
  const vtkIdType n = vtkIdType(f.id.size());
  vtkNew<vtkPolyData> poly;
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(n);
  vtkNew<vtkCellArray> verts;
  for (vtkIdType i = 0; i < n; ++i) {
    points->SetPoint(i, f.points[3 * i], f.points[3 * i + 1], f.points[3 * i + 2]);
    verts->InsertNextCell(1, &i);
  }
  poly->SetPoints(points);
  poly->SetVerts(verts);

  vtkNew<vtkTypeInt64Array> id;
  id->SetName("id");
  vtkNew<vtkIntArray> group;
  group->SetName("group");
  for (vtkIdType i = 0; i < n; ++i) {
    id->InsertNextValue(f.id[std::size_t(i)]);
    group->InsertNextValue(f.group[std::size_t(i)]);
  }
  poly->GetPointData()->AddArray(id);
  poly->GetPointData()->AddArray(group);
  add_arrays(poly->GetPointData(), f.arrays, n);
  if (!f.group_names.empty()) {  // so that a frame read back as particles keeps its groups
    vtkNew<vtkStringArray> names;
    names->SetName("group_names");
    for (const std::string& g : f.group_names) names->InsertNextValue(g);
    poly->GetFieldData()->AddArray(names);
  }
  add_time(poly, f.time);
  write_xml<vtkXMLPolyDataWriter>(path, poly);
}

Frame read_vtp(const fs::path& path) {
  if (!fs::exists(path)) throw std::runtime_error(path.string() + ": no such file");
  vtkNew<vtkXMLPolyDataReader> r;
  r->SetFileName(path.c_str());
  r->Update();
  vtkPolyData* poly = r->GetOutput();
  Frame f;
  const vtkIdType n = poly->GetNumberOfPoints();
  for (vtkIdType i = 0; i < n; ++i) {
    double p[3];
    poly->GetPoint(i, p);
    f.points.insert(f.points.end(), p, p + 3);
  }
  vtkPointData* pd = poly->GetPointData();
  for (int k = 0; k < pd->GetNumberOfArrays(); ++k) {
    vtkDataArray* a = pd->GetArray(k);
    const std::string name = a->GetName();
    if (name == "id") {
      for (vtkIdType i = 0; i < n; ++i) f.id.push_back(std::int64_t(a->GetTuple1(i)));
    } else if (name == "group") {
      for (vtkIdType i = 0; i < n; ++i) f.group.push_back(std::int32_t(a->GetTuple1(i)));
    } else {
      PointArray out{name, a->GetNumberOfComponents(), {}};
      for (vtkIdType i = 0; i < n; ++i)
        for (int c = 0; c < out.components; ++c) out.values.push_back(a->GetComponent(i, c));
      f.arrays.push_back(std::move(out));
    }
  }
  if (vtkDataArray* t = poly->GetFieldData()->GetArray("TimeValue")) f.time = t->GetTuple1(0);
  if (auto* g = vtkStringArray::SafeDownCast(poly->GetFieldData()->GetAbstractArray("group_names")))
    for (vtkIdType k = 0; k < g->GetNumberOfValues(); ++k) f.group_names.push_back(g->GetValue(k));
  return f;
}

void write_vti(const fs::path& path, const ImageFrame& f) {
  vtkNew<vtkImageData> image;
  image->SetDimensions(int(f.n[0]), int(f.n[1]), int(f.n[2]));
  image->SetOrigin(f.origin.data());
  image->SetSpacing(f.spacing.data());
  add_arrays(image->GetPointData(), f.arrays, vtkIdType(f.n[0] * f.n[1] * f.n[2]));
  add_time(image, f.time);
  write_xml<vtkXMLImageDataWriter>(path, image);
}

FrameSeries::FrameSeries(fs::path out_dir, std::string stem, std::string extension)
    : dir_(std::move(out_dir)), stem_(std::move(stem)), extension_(std::move(extension)) {
  fs::create_directories(dir_ / "frames");
}

std::string FrameSeries::name(std::size_t index) const { return fmt::format("frames/{}_{:06d}.{}", stem_, index, extension_); }

void FrameSeries::write(const Frame& frame) {
  const std::string file = name(entries_.size());
  if (vtk_) write_vtp(dir_ / file, frame);
  if (xyz_) write_xyz(dir_ / fs::path(file).replace_extension(".xyz"), frame);
  add(frame.time, file);
}

void FrameSeries::write_piece(const Frame& piece, int rank, int ranks, const std::function<void()>& all_written, const Frame* gathered) {
  if (xyz_ && gathered) write_xyz(dir_ / fs::path(name(entries_.size())).replace_extension(".xyz"), *gathered);
  const fs::path whole = fs::path(name(entries_.size())).replace_extension(".pvtp");
  const std::string stem = whole.stem().string();
  write_vtp(dir_ / whole.parent_path() / fmt::format("{}_p{}.vtp", stem, rank), piece);
  all_written();
  entries_.emplace_back(piece.time, whole.string());
  if (rank != 0) return;
  // The arrays as write_vtp writes them: id Int64, group Int32, the rest Float64.
  std::string t = "<?xml version=\"1.0\"?>\n<VTKFile type=\"PPolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
                  "  <PPolyData GhostLevel=\"0\">\n    <PPointData>\n"
                  "      <PDataArray type=\"Int64\" Name=\"id\"/>\n      <PDataArray type=\"Int32\" Name=\"group\"/>\n";
  for (const PointArray& a : piece.arrays)
    t += fmt::format("      <PDataArray type=\"Float64\" Name=\"{}\" NumberOfComponents=\"{}\"/>\n", a.name, a.components);
  t += "    </PPointData>\n    <PPoints>\n      <PDataArray type=\"Float64\" NumberOfComponents=\"3\"/>\n    </PPoints>\n";
  for (int r = 0; r < ranks; ++r) t += fmt::format("    <Piece Source=\"{}_p{}.vtp\"/>\n", stem, r);
  t += "  </PPolyData>\n</VTKFile>\n";
  write_atomically(dir_ / whole, t);
  write_collection();
}

void write_xyz(const fs::path& path, const Frame& f) {
  const std::size_t n = f.id.size();
  std::string t = fmt::format("{}\nLattice=\"{:.17g} 0 0 0 {:.17g} 0 0 0 {:.17g}\" Origin=\"{:.17g} {:.17g} {:.17g}\" pbc=\"{} {} {}\" Time={:.17g} "
                              "Properties=species:S:1:pos:R:3:id:I:1",
                              n, f.hi[0] - f.lo[0], f.hi[1] - f.lo[1], f.hi[2] - f.lo[2], f.lo[0], f.lo[1], f.lo[2], f.periodic[0] ? "T" : "F",
                              f.periodic[1] ? "T" : "F", f.periodic[2] ? "T" : "F", f.time);
  for (const PointArray& a : f.arrays) t += fmt::format(":{}:R:{}", a.name, a.components);
  t += "\n";
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t g = std::size_t(f.group[i]);
    t += g < f.group_names.size() ? f.group_names[g] : fmt::format("g{}", g);
    for (std::size_t a = 0; a < 3; ++a) t += fmt::format(" {:.17g}", f.points[3 * i + a]);
    t += fmt::format(" {}", f.id[i]);
    for (const PointArray& a : f.arrays)
      for (int c = 0; c < a.components; ++c) t += fmt::format(" {:.17g}", a.values[std::size_t(a.components) * i + std::size_t(c)]);
    t += "\n";
  }
  write_atomically(path, t);
}

void FrameSeries::write(const ImageFrame& frame) {
  const std::string file = name(entries_.size());
  write_vti(dir_ / file, frame);
  add(frame.time, file);
}

void FrameSeries::add(double time, const std::string& file) {
  entries_.emplace_back(time, file);
  if (vtk_) write_collection();
}

void FrameSeries::write_collection() const {
  std::string pvd = "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n";
  for (const auto& [t, file] : entries_) pvd += fmt::format("    <DataSet timestep=\"{:.17g}\" part=\"0\" file=\"{}\"/>\n", t, file);
  pvd += "  </Collection>\n</VTKFile>\n";
  write_atomically(dir_ / (stem_ + ".pvd"), pvd);
}

void FrameSeries::restore(std::vector<std::pair<double, std::string>> entries, bool tidy) {
  for (std::size_t k = 0; k < entries.size(); ++k) {
    const std::string& file = entries[k].second;
    const bool whole = extension_ == "vtp" && file == fs::path(name(k)).replace_extension(".pvtp").string();
    if (file != name(k) && !whole) throw CheckpointError(fmt::format("frame {} of {}.pvd is named {}, expected {}", k, stem_, file, name(k)));
  }
  entries_ = std::move(entries);
  if (!tidy) return;
  // A frame's files: PREFIX + its index + "." + the extension, ".xyz", ".pvtp" or "_pR.vtp" (rank R's piece).
  const std::string prefix = stem_ + "_";
  const auto frame_file = [&](const std::string& rest) {
    if (rest == "." + extension_ || rest == ".xyz" || rest == ".pvtp") return true;
    return rest.size() > 6 && rest.starts_with("_p") && rest.ends_with(".vtp") &&
           rest.find_first_not_of("0123456789", 2) == rest.size() - 4;
  };
  for (const auto& f : fs::directory_iterator(dir_ / "frames")) {
    const std::string file = f.path().filename().string();
    if (file.rfind(prefix, 0) != 0) continue;
    const std::size_t end = file.find_first_not_of("0123456789", prefix.size());
    if (end == std::string::npos || end == prefix.size() || end - prefix.size() > 18 || !frame_file(file.substr(end))) continue;
    if (std::stoull(file.substr(prefix.size(), end - prefix.size())) >= entries_.size()) fs::remove(f.path());
  }
  if (vtk_) write_collection();
}

ThermoTable::ThermoTable(fs::path file, std::vector<std::string> columns) : file_(std::move(file)), columns_(columns.size()) {
  text_ = "step";
  for (const auto& c : columns) text_ += "," + c;
  text_ += "\n";
}

void ThermoTable::add(const std::vector<double>& row, std::uint64_t step) {
  if (row.size() != columns_) throw std::logic_error("thermo row has the wrong number of columns");
  text_ += std::to_string(step);
  for (double v : row) text_ += fmt::format(",{}", v);
  text_ += "\n";
}

void ThermoTable::flush() const { write_atomically(file_, text_); }

void ThermoTable::restore(std::string text) {
  if (text.rfind(text_.substr(0, text_.find('\n') + 1), 0) != 0 || (!text.empty() && text.back() != '\n')) {
    throw CheckpointError(fmt::format("{}: the checkpoint's thermo rows do not have this case's columns", file_.string()));
  }
  text_ = std::move(text);
}

std::string json_escape(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          out += fmt::format("\\u{:04x}", int(c));
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

JsonObject& JsonObject::add(const std::string& key, const std::string& value) {
  items_.emplace_back(key, json_escape(value));
  return *this;
}
JsonObject& JsonObject::add(const std::string& key, double value) {
  items_.emplace_back(key, std::isfinite(value) ? fmt::format("{}", value) : "null");
  return *this;
}
JsonObject& JsonObject::add(const std::string& key, std::uint64_t value) {
  items_.emplace_back(key, std::to_string(value));
  return *this;
}
JsonObject& JsonObject::add(const std::string& key, const JsonObject& value) {
  items_.emplace_back(key, value.str(2));
  return *this;
}

std::string JsonObject::str(int indent) const {
  const std::string pad(std::size_t(indent) + 2, ' ');
  std::string out = "{\n";
  for (std::size_t k = 0; k < items_.size(); ++k) {
    out += pad + json_escape(items_[k].first) + ": " + items_[k].second + (k + 1 < items_.size() ? ",\n" : "\n");
  }
  return out + std::string(std::size_t(indent), ' ') + "}";
}

}  // namespace spam::app
