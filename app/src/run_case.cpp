#include "spam/app/run_case.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <fstream>
#include <optional>
#include <sstream>

#include <fmt/format.h>

#include "spam/app/case_loader.hpp"
#include "spam/app/output.hpp"
#include "spam/core/checkpoint.hpp"
#include "spam/sph/local_fields.hpp"

namespace spam::app {

namespace fs = std::filesystem;

namespace {

constexpr const char* kVersion = "0.1.0";

// The box in three dimensions for the files that want three (extended XYZ, LAMMPS data): the
// unused axes of 1D and 2D get [-0.5, 0.5], a unit thickness, and are not periodic.
template <int D>
void padded_box(const Box<D>& box, std::array<double, 3>& lo, std::array<double, 3>& hi, std::array<bool, 3>& periodic) {
  lo = {-0.5, -0.5, -0.5};
  hi = {0.5, 0.5, 0.5};
  periodic = {false, false, false};
  for (int a = 0; a < D; ++a) {
    lo[std::size_t(a)] = box.lo[a];
    hi[std::size_t(a)] = box.hi[a];
    periodic[std::size_t(a)] = box.periodic[a];
  }
}

template <int D>
Frame make_frame(System<D>& s, const State<D>& y, std::uint64_t step, double time, const std::vector<std::unique_ptr<Diagnostic<D>>>& diagnostics) {
  Frame f;
  f.time = time;
  f.step = step;
  const std::size_t n = y.particles();
  const auto x = y.x();
  const auto v = y.v();
  f.points.assign(3 * n, 0.0);
  PointArray velocity{"velocity", 3, std::vector<double>(3 * n, 0.0)};
  for (std::size_t i = 0; i < n; ++i) {
    for (int a = 0; a < D; ++a) {
      f.points[3 * i + std::size_t(a)] = x(a, Eigen::Index(i));
      velocity.values[3 * i + std::size_t(a)] = v(a, Eigen::Index(i));
    }
  }
  f.arrays.push_back(std::move(velocity));
  for (std::size_t k = 0; k < y.layout().fields.size(); ++k) {
    const auto field = y.field(k);
    f.arrays.push_back({y.layout().fields[k], 1, {field.begin(), field.end()}});
  }
  for (auto& [name, values] : s.particle_arrays(time, y)) f.arrays.push_back({name, 1, std::move(values)});
  for (const auto& d : diagnostics)
    for (auto& a : d->particle_arrays(s, y, time)) f.arrays.push_back({std::move(a.name), a.components, std::move(a.values)});
  if (!s.particles().mass.empty()) f.arrays.push_back({"mass", 1, s.particles().mass});  // rezoned
  f.id = s.particles().id;
  f.group.assign(s.particles().group.begin(), s.particles().group.end());
  f.group_names = s.particles().group_names;
  padded_box(s.box(), f.lo, f.hi, f.periodic);
  return f;
}

// The grid fields (sph/local_fields.hpp): density, momentum density, velocity, kinetic energy
// density (Eq. 22), temperature, and with `stress` the pressure and its tensor; the mean of the
// samples since the last frame where the case averages them, else the frame's state alone.
template <int D>
ImageFrame make_fields(System<D>& s, const State<D>& y, const typename Simulation<D>::FieldOutput& out, double time,
                       const std::vector<std::unique_ptr<Diagnostic<D>>>& diagnostics) {
  sph::LocalFields<D>* fields = nullptr;
  for (const auto& d : diagnostics)
    if (auto* a = dynamic_cast<sph::FieldAverage<D>*>(d.get())) fields = &a->fields();
  std::optional<sph::LocalFields<D>> now;
  if (!fields || fields->samples() == 0) {
    now.emplace(sph::field_grid<D>(out, s.box()), out.h, out.stress);
    now->sample(s, y, time);
  }
  const sph::LocalFields<D>& source = now ? *now : *fields;
  const auto r = source.average();
  if (fields) fields->clear();
  ImageFrame f;
  f.time = time;
  const sph::Grid<D>& g = source.grid();
  for (int a = 0; a < D; ++a) {
    f.n[std::size_t(a)] = g.n[std::size_t(a)];
    f.origin[std::size_t(a)] = g.origin[a];
    f.spacing[std::size_t(a)] = g.spacing[a];
  }
  const std::size_t p = g.points();
  // Vectors padded to 3 components, tensors to 3 x 3 (row by row), as ParaView reads them.
  const auto padded = [&](const std::string& name, const std::vector<double>& v) {
    PointArray a{name, 3, std::vector<double>(3 * p, 0.0)};
    for (std::size_t i = 0; i < p; ++i)
      for (int c = 0; c < D; ++c) a.values[3 * i + std::size_t(c)] = v[D * i + std::size_t(c)];
    return a;
  };
  f.arrays = {{"density", 1, r.density}, padded("momentum", r.momentum), padded("velocity", r.velocity), {"energy_density", 1, r.energy},
              {"temperature", 1, r.temperature}};
  if (out.stress) {
    PointArray t{"pressure_tensor", 9, std::vector<double>(9 * p, 0.0)};
    for (std::size_t i = 0; i < p; ++i)
      for (int a = 0; a < D; ++a)
        for (int b = 0; b < D; ++b) t.values[9 * i + std::size_t(3 * a + b)] = r.pressure_tensor[D * D * i + std::size_t(a + D * b)];
    f.arrays.push_back({"pressure", 1, r.pressure});
    f.arrays.push_back(std::move(t));
  }
  return f;
}

constexpr const char* kCheckpointFile = "checkpoint.bin";

using Entries = std::vector<std::pair<double, std::string>>;

void save_row(ArchiveWriter& w, const ThermoRow& r) {
  w.u64(r.step);
  for (const double v : {r.time, r.kinetic, r.potential}) w.f64(v);
  w.array(r.extra);
}
ThermoRow load_row(ArchiveReader& r) {
  ThermoRow row;
  row.step = r.u64("thermo row step");
  row.time = r.f64("thermo row time");
  row.kinetic = r.f64("thermo row kinetic energy");
  row.potential = r.f64("thermo row potential energy");
  row.extra = r.array<double>("thermo row columns");
  return row;
}
void save_entries(ArchiveWriter& w, const Entries& e) {
  w.u64(e.size());
  for (const auto& [t, name] : e) {
    w.f64(t);
    w.str(name);
  }
}
Entries load_entries(ArchiveReader& r) {
  Entries e(r.count("frame entries", 16));
  for (auto& [t, name] : e) {
    t = r.f64("frame time");
    name = r.str("frame file");
  }
  return e;
}

// What the output writers have done by a checkpoint: the thermo rows, the frame collections and
// the energy-drift bookkeeping of run.json.
struct OutputState {
  std::string thermo;
  Entries particle_frames, field_frames;
  ThermoRow first, last;
  bool have_first = false;
  double max_drift = 0.0, scale = 0.0;

  void save(ArchiveWriter& w) const {
    w.section("output");
    w.str(thermo);
    save_entries(w, particle_frames);
    save_entries(w, field_frames);
    save_row(w, first);
    save_row(w, last);
    w.boolean(have_first);
    w.f64(max_drift);
    w.f64(scale);
  }
  static OutputState load(ArchiveReader& r) {
    r.section("output");
    OutputState o;
    o.thermo = r.str("thermo rows");
    o.particle_frames = load_entries(r);
    o.field_frames = load_entries(r);
    o.first = load_row(r);
    o.last = load_row(r);
    o.have_first = r.boolean("first thermo row");
    o.max_drift = r.f64("energy drift");
    o.scale = r.f64("energy scale");
    return o;
  }
};

// The head of every checkpoint: the case as it was run (its text and --set overrides), so that
// --restart rebuilds exactly the same simulation.
void save_case(ArchiveWriter& w, const CaseDocument& doc, const CaseInfo& info) {
  w.section("case");
  w.str(info.name);
  w.u64(std::uint64_t(info.dimension));
  w.str(doc.file());
  w.str(doc.text());
  w.u64(doc.overrides().size());
  for (const auto& o : doc.overrides()) w.str(o);
}
CaseDocument load_case_section(ArchiveReader& r) {
  r.section("case");
  const std::string name = r.str("case name");
  r.u64("dimension");
  const std::string file = r.str("case file name");
  CaseDocument doc = CaseDocument::parse(r.str("case text"), file);
  const std::size_t n = r.count("overrides", 8);
  for (std::size_t k = 0; k < n; ++k) doc.set(r.str("override"));
  return doc;
}

// Writes thermo rows and frames as the run goes, checkpoints, and the progress line.
template <int D>
class OutputObserver final : public Observer<D> {
 public:
  OutputObserver(const fs::path& out, const RunOptions& o, const std::optional<typename Simulation<D>::FieldOutput>& fields,
                 typename Simulation<D>::OutputChoices choices, std::string case_head,
                 const std::vector<std::unique_ptr<Diagnostic<D>>>& diagnostics)
      : diagnostics_(diagnostics), choices_(std::move(choices)), frames_(out, "particles", "vtp"), out_(out), progress_(o.progress),
        interrupt_(o.interrupt),
        case_head_(std::move(case_head)), last_flush_(std::chrono::steady_clock::now()) {
    frames_.formats(choices_.vtk, choices_.xyz);
    if (fields) {
      fields_ = *fields;
      field_frames_.emplace(out, "fields", "vti");
    }
  }

  /// Goes on from a checkpoint's output state (before the run calls columns()).
  /// (`root`: the writer of a decomposed run's rank 0, or of one process, which tidies the files.)
  void restore(OutputState s, bool root) {
    if (choices_.frames) frames_.restore(std::move(s.particle_frames), root);
    if (field_frames_) field_frames_->restore(std::move(s.field_frames), root);
    else if (!s.field_frames.empty()) throw CheckpointError("the checkpoint has grid-field frames, the case has no [fields]");
    pending_thermo_ = std::move(s.thermo);
    first_ = s.first;
    last_ = s.last;
    have_first_ = s.have_first;
    max_drift_ = s.max_drift;
    scale_ = s.scale;
  }

  void columns(const std::vector<std::string>& extra) override {
    std::vector<std::string> c{"time", "kinetic_energy", "potential_energy", "total_energy"};
    c.insert(c.end(), extra.begin(), extra.end());
    thermo_.emplace(out_ / "thermo.csv", c);
    if (pending_thermo_) thermo_->restore(std::move(*pending_thermo_));
    pending_thermo_.reset();
    // With a thermostat reservoir, the conserved quantity is total + reservoir energy.
    const auto it = std::find(extra.begin(), extra.end(), "conserved_energy");
    conserved_ = it == extra.end() ? -1 : int(it - extra.begin());
  }

  // The thermo file goes to disk first, so that it never holds fewer rows than the checkpoint.
  // A counting pass sizes the archive, which then holds the payload once, written to the file
  // in its frame without another copy.
  void checkpoint(const Simulation<D>& sim, const ResumePoint& at) override {
    thermo_->flush();
    const OutputState state{thermo_->text(), frames_.entries(), field_frames_ ? field_frames_->entries() : Entries{}, first_, last_,
                            have_first_, max_drift_, scale_};
    ArchiveWriter size = ArchiveWriter::counter();
    save(sim, at, size);
    state.save(size);
    ArchiveWriter w;
    w.reserve(case_head_.size() + size.size());
    w.append(case_head_);
    save(sim, at, w);
    state.save(w);
    write_atomically(out_ / kCheckpointFile, [&](std::ostream& out) { write_framed_checkpoint(out, w.bytes()); });
  }

  void thermo(const ThermoRow& r) override {
    std::vector<double> row{r.time, r.kinetic, r.potential, r.total()};
    row.insert(row.end(), r.extra.begin(), r.extra.end());
    thermo_->add(row, r.step);
    if (!have_first_) {
      first_ = r;
      have_first_ = true;
    }
    last_ = r;
    // Relative to the larger of the initial conserved energy and the largest kinetic energy seen,
    // so that a run starting at rest (E = 0) still reports a meaningful drift.
    const double e0 = conserved(first_), e = conserved(r);
    scale_ = std::max({scale_, std::abs(e0), std::abs(r.kinetic)});
    if (scale_ > 0.0) max_drift_ = std::max(max_drift_, std::abs(e - e0) / scale_);
    if (const auto now = std::chrono::steady_clock::now(); now - last_flush_ > std::chrono::seconds(5)) {
      thermo_->flush();
      last_flush_ = now;
    }
  }

  void frame(System<D>& s, const State<D>& y, std::uint64_t step, double time) override {
    if (choices_.frames) {
      Frame f = make_frame(s, y, step, time, diagnostics_);
      if (choices_.arrays) f.arrays = chosen(std::move(f.arrays), *choices_.arrays, choices_.arrays_key);
      frames_.write(f);
    }
    if (fields_) field_frames_->write(make_fields(s, y, *fields_, time, diagnostics_));
    thermo_->flush();
  }
  /// An MPI run's frame: this rank's piece, with the arrays the case chose (RankObserver); with
  /// extended XYZ frames also the whole frame, gathered at rank 0, which writes it.
  void write_piece(Frame f, Communicator& comm) {
    if (!choices_.frames) return;
    if (choices_.arrays) f.arrays = chosen(std::move(f.arrays), *choices_.arrays, choices_.arrays_key);
    const std::optional<Frame> whole = choices_.xyz ? gathered(f, comm) : std::nullopt;
    frames_.write_piece(f, comm.rank(), comm.size(), [&] { comm.sum(0.0); }, whole ? &*whole : nullptr);
    if (thermo_) thermo_->flush();
  }
  /// An MPI run's grid fields: every rank samples its own particles into the sums of every rank
  /// (LocalFields::sample), rank 0 writes the frame.
  void write_fields(System<D>& s, const State<D>& y, double time, bool root) {
    if (!fields_) return;
    ImageFrame f = make_fields(s, y, *fields_, time, diagnostics_);
    if (root) field_frames_->write(f);
  }

  void progress(double fraction, double steps_per_second) override {
    if (!progress_) return;
    const double remaining = fraction > 0 ? (1.0 - fraction) / fraction * elapsed() : 0.0;
    std::fprintf(stderr, "\r[%5.1f%%] %10.4g steps/s  ETA %6.0f s ", 100.0 * fraction, steps_per_second, remaining);
    if (fraction >= 1.0) std::fputc('\n', stderr);
    std::fflush(stderr);
  }

  /// The energy that should be constant: total, or total + reservoir with a thermostat.
  double conserved(const ThermoRow& r) const { return conserved_ < 0 ? r.total() : r.extra[std::size_t(conserved_)]; }

  void finish() {
    if (thermo_) thermo_->flush();
  }
  bool interrupted() const override { return interrupt_ && *interrupt_; }
  const ThermoRow& first() const { return first_; }
  const ThermoRow& last() const { return last_; }
  double max_drift() const { return max_drift_; }
  std::size_t frames() const { return frames_.count(); }

 private:
  double elapsed() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }

  // Every rank's piece of a frame gathered at rank 0, in the order of the ids (collective; the
  // other ranks get nothing): the extended XYZ file is one file a frame.
  static std::optional<Frame> gathered(const Frame& piece, Communicator& comm) {
    std::size_t width = 5;  // id, group, x, y, z, then the arrays' components
    for (const PointArray& a : piece.arrays) width += std::size_t(a.components);
    std::vector<double> mine;
    mine.reserve(piece.id.size() * width);
    for (std::size_t i = 0; i < piece.id.size(); ++i) {
      mine.insert(mine.end(), {double(piece.id[i]), double(piece.group[i]), piece.points[3 * i], piece.points[3 * i + 1], piece.points[3 * i + 2]});
      for (const PointArray& a : piece.arrays)
        for (int c = 0; c < a.components; ++c) mine.push_back(a.values[std::size_t(a.components) * i + std::size_t(c)]);
    }
    const std::vector<double> all = comm.gather(mine, 0);
    if (comm.rank() != 0) return std::nullopt;
    const std::size_t n = all.size() / width;
    std::vector<std::size_t> order(n);
    std::iota(order.begin(), order.end(), std::size_t(0));
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return all[width * a] < all[width * b]; });
    Frame whole = piece;  // its time, box, group names and arrays' names
    whole.points.resize(3 * n);
    whole.id.resize(n);
    whole.group.resize(n);
    for (PointArray& a : whole.arrays) a.values.resize(std::size_t(a.components) * n);
    for (std::size_t r = 0; r < n; ++r) {
      const double* row = all.data() + width * order[r];
      whole.id[r] = std::int64_t(row[0]);
      whole.group[r] = std::int32_t(row[1]);
      std::copy(row + 2, row + 5, whole.points.begin() + std::ptrdiff_t(3 * r));
      std::size_t k = 5;
      for (PointArray& a : whole.arrays)
        for (int c = 0; c < a.components; ++c) a.values[std::size_t(a.components) * r + std::size_t(c)] = row[k++];
    }
    return whole;
  }

  // The frame arrays the case asked for ([output] arrays), in its order; a name the frames do
  // not have is the case's error, found at the first frame (the arrays come from the terms and
  // diagnostics as they run).
  static std::vector<PointArray> chosen(std::vector<PointArray> all, const std::vector<std::string>& names, const std::string& key) {
    std::string have;
    for (const PointArray& a : all) have += (have.empty() ? "" : ", ") + a.name;
    std::vector<PointArray> out;
    for (const std::string& n : names) {
      const auto it = std::find_if(all.begin(), all.end(), [&](const PointArray& a) { return a.name == n; });
      if (it == all.end()) {
        throw ConfigError(fmt::format("{}: the frames have no per-particle array \"{}\"; this run's are {} (id and group come always)", key, n,
                                      have.empty() ? "none" : have));
      }
      out.push_back(std::move(*it));
    }
    return out;
  }

  const std::vector<std::unique_ptr<Diagnostic<D>>>& diagnostics_;
  typename Simulation<D>::OutputChoices choices_;
  FrameSeries frames_;
  std::optional<typename Simulation<D>::FieldOutput> fields_;
  std::optional<FrameSeries> field_frames_;
  fs::path out_;
  std::optional<ThermoTable> thermo_;
  bool progress_;
  const volatile std::sig_atomic_t* interrupt_;
  std::string case_head_;                     // the checkpoint's "case" section, written once
  std::optional<std::string> pending_thermo_;  // thermo rows restored from a checkpoint
  std::chrono::steady_clock::time_point last_flush_, start_ = std::chrono::steady_clock::now();
  ThermoRow first_, last_;
  int conserved_ = -1;  // index of conserved_energy in ThermoRow::extra, or -1
  bool have_first_ = false;
  double max_drift_ = 0.0, scale_ = 0.0;
};

// The observer of an MPI run: every rank writes its piece of each frame (its own particles, the
// first Domain::owned of its state), rank 0 the frame's .pvtp, thermo.csv, the checkpoints (of
// the whole simulation, gathered by run() for it: Simulation::redecompose) and the rest.
template <int D>
class RankObserver final : public Observer<D> {
 public:
  RankObserver(OutputObserver<D>& local, Communicator& comm, const std::vector<std::unique_ptr<Diagnostic<D>>>& diagnostics,
               const volatile std::sig_atomic_t* interrupt)
      : local_(local), root_(comm.rank() == 0), comm_(comm), diagnostics_(diagnostics), interrupt_(interrupt) {}
  void columns(const std::vector<std::string>& c) override {
    if (root_) local_.columns(c);
  }
  void thermo(const ThermoRow& r) override {
    if (root_) local_.thermo(r);
  }
  void frame(System<D>& s, const State<D>& y, std::uint64_t step, double time) override {
    Frame f = make_frame(s, y, step, time, diagnostics_);  // (every rank: it evaluates the terms on all)
    const std::size_t n = s.owned(y);
    f.points.resize(3 * n);
    f.id.resize(n);
    f.group.resize(n);
    for (PointArray& a : f.arrays) a.values.resize(std::size_t(a.components) * n);
    local_.write_piece(std::move(f), comm_);
    local_.write_fields(s, y, time, root_);
  }
  void progress(double fraction, double steps_per_second) override {
    if (root_) local_.progress(fraction, steps_per_second);
  }
  bool interrupted() const override { return interrupt_ && *interrupt_; }
  void checkpoint(const Simulation<D>& sim, const ResumePoint& at) override {
    if (root_) local_.checkpoint(sim, at);
  }

 private:
  OutputObserver<D>& local_;  // this rank's writer: rank 0's writes every file, the others' their pieces
  bool root_;
  Communicator& comm_;
  const std::vector<std::unique_ptr<Diagnostic<D>>>& diagnostics_;
  const volatile std::sig_atomic_t* interrupt_;
};

// Cuts the whole simulation, which every rank holds alike (built from the case, restored from a
// checkpoint, or gathered at one), into one domain a rank (core/domain.hpp): the grid `asked`
// (--grid), else the one with the fewest ghosts, at the cuts its particles ask for now; each rank
// keeps its domain's particles and their rows of the method's history and of the diagnostics'
// and terms' per-particle data. With `rebuild` the ghosts and the neighbour list are made at once (a
// checkpoint's run goes on from here, as a restart from it does), else at the first step.
template <int D>
void cut(Simulation<D>& sim, const std::shared_ptr<Communicator>& comm, const std::vector<int>& asked, bool rebuild) {
  const NeighbourList<D>* list = sim.system.neighbours();
  const Box<D>& box = sim.system.box();
  const auto x = sim.state.x();
  const Vec<D> lo = x.rowwise().minCoeff(), hi = x.rowwise().maxCoeff();
  Vec<D> from = lo, to = hi;
  for (int a = 0; a < D; ++a)
    if (box.periodic[a]) from[a] = box.lo[a], to[a] = box.hi[a];
  std::shared_ptr<Domain<D>> domain;
  try {
    // Verlet rebuilds only at a step's start; a method that may rebuild within a step (a
    // minimize stage's FIRE among them) has the ghosts of one more skin, for the list it rebuilds
    // there (Domain::coverage).
    const bool within = sim.integrator->name() != "verlet" || !sim.stage_methods.empty();
    const double halo = list->list_radius() + (within ? list->skin() : 0.0);
    typename Domain<D>::Grid grid{};
    if (asked.empty()) {
      grid = Domain<D>::choose_grid(box, hi - lo, comm->size(), list->list_radius() + list->skin());
    } else {
      if (asked.size() != std::size_t(D)) {
        throw std::invalid_argument(fmt::format("--grid {} names {} axes; the case is {}D", fmt::join(asked, "x"), asked.size(), D));
      }
      std::copy(asked.begin(), asked.end(), grid.begin());
    }
    domain = std::make_shared<Domain<D>>(comm, box, grid, from, to, list->cutoff(), halo);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(fmt::format("mpirun -np {}: {}", comm->size(), e.what()));
  }
  const std::vector<State<D>*> carried = sim.carried();
  sim.system.decompose(std::move(domain), sim.state, carried);
  if (rebuild) sim.system.begin_step(sim.state, carried);
}

// Under mpirun: refuses what a decomposed run cannot do yet, naming it, and cuts the box into
// one domain a rank (cut()). Every rank built the whole case the same way; each keeps its
// domain's particles.
template <int D>
void decompose(Simulation<D>& sim, const std::shared_ptr<Communicator>& comm, const std::vector<int>& grid, bool restored) {
  const auto refuse = [&](const std::string& what) {
    throw ConfigError(fmt::format("mpirun -np {}: {} is not distributed over ranks yet; run this case in one process (without mpirun)",
                                  comm->size(), what));
  };
  for (const Term<D>* t : sim.system.terms())
    if (!t->traits().distributed) refuse(fmt::format("term {}", t->name()));
  for (const auto& o : sim.operations)
    if (!o.op->distributed()) refuse(fmt::format("operation {}", o.op->name()));
  for (const auto& d : sim.diagnostics)
    if (!d->distributed()) refuse(fmt::format("diagnostic {}", d->name()));
  const NeighbourList<D>* list = sim.system.neighbours();
  if (!list) refuse("a model without pair forces (nothing to decompose)");
  cut(sim, comm, grid, restored);
  sim.redecompose = [comm, grid](Simulation<D>& s) { cut(s, comm, grid, true); };
}

// The particles a LAMMPS data file holds, a row each: id, group, mass, x (D), v (D). Under a
// decomposition each rank packs its own and rank 0 gets every rank's (collective; the others get
// theirs back).
template <int D>
std::vector<double> data_rows(const Simulation<D>& sim) {
  const Particles& p = sim.system.particles();
  const std::size_t n = sim.system.owned(sim.state);
  std::vector<double> rows;
  rows.reserve(n * (3 + 2 * D));
  for (std::size_t i = 0; i < n; ++i) {
    rows.insert(rows.end(), {double(p.id[i]), double(p.group[i]), sim.system.mass(i)});
    for (int a = 0; a < D; ++a) rows.push_back(sim.state.x()(a, Eigen::Index(i)));
    for (int a = 0; a < D; ++a) rows.push_back(sim.state.v()(a, Eigen::Index(i)));
  }
  return sim.system.gather_at_root(std::move(rows));
}

// The particles `rows` (data_rows) as a LAMMPS data file (`write_data`, atom style atomic), which
// read_data and spam's own reader take: ids from 1 in spam's id order, a type per group (type
// k + 1 is group k, its name in the Masses comment), the box, the positions (wrapped into the box
// on periodic axes) and the velocities. An open axis gets the box's bounds widened to hold every
// particle, since LAMMPS drops atoms outside a data file's box; the unused axes of 1D and 2D get
// [-0.5, 0.5].
template <int D>
std::string lammps_data(const Simulation<D>& sim, const std::vector<double>& rows, const std::string& name) {
  constexpr std::size_t stride = 3 + 2 * D;
  const Box<D>& box = sim.system.box();
  const Particles& p = sim.system.particles();
  const std::size_t n = rows.size() / stride;
  const auto row = [&](std::size_t i) { return rows.data() + stride * i; };
  std::array<double, 3> lo, hi;
  std::array<bool, 3> periodic;
  padded_box(box, lo, hi, periodic);
  std::vector<std::array<double, 3>> x(n, {0.0, 0.0, 0.0});
  for (int a = 0; a < D; ++a) {
    const double length = box.hi[a] - box.lo[a];
    for (std::size_t i = 0; i < n; ++i) {
      double q = row(i)[3 + a];
      if (periodic[std::size_t(a)]) {
        q -= length * std::floor((q - box.lo[a]) / length);
        if (q >= box.hi[a]) q = box.lo[a];  // round-off at the upper face
      }
      x[i][std::size_t(a)] = q;
    }
    if (!periodic[std::size_t(a)]) {
      for (std::size_t i = 0; i < n; ++i) {
        lo[std::size_t(a)] = std::min(lo[std::size_t(a)], x[i][std::size_t(a)]);
        hi[std::size_t(a)] = std::max(hi[std::size_t(a)], x[i][std::size_t(a)]);
      }
    }
  }
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t(0));
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return row(a)[0] < row(b)[0]; });
  std::string t = fmt::format("LAMMPS data file written by spam: case {}, t = {:.17g}, step {}\n\n{} atoms\n{} atom types\n\n", name, sim.time,
                              sim.step, n, p.group_names.size());
  for (std::size_t a = 0; a < 3; ++a) t += fmt::format("{:.17g} {:.17g} {}lo {}hi\n", lo[a], hi[a], "xyz"[a], "xyz"[a]);
  t += "\nMasses\n\n";
  std::vector<double> mass(p.group_names.size(), sim.system.mass());  // one a group (the loader checked)
  for (std::size_t i = n; i-- > 0;) mass[std::size_t(row(i)[1])] = row(i)[2];
  for (std::size_t g = 0; g < p.group_names.size(); ++g) t += fmt::format("{} {:.17g} # {}\n", g + 1, mass[g], p.group_names[g]);
  t += "\nAtoms # atomic\n\n";
  for (std::size_t r = 0; r < n; ++r) {
    const std::size_t i = order[r];
    t += fmt::format("{} {} {:.17g} {:.17g} {:.17g}\n", r + 1, std::size_t(row(i)[1]) + 1, x[i][0], x[i][1], x[i][2]);
  }
  t += "\nVelocities\n\n";
  for (std::size_t r = 0; r < n; ++r) {
    const std::size_t i = order[r];
    std::array<double, 3> v{0.0, 0.0, 0.0};
    for (int a = 0; a < D; ++a) v[std::size_t(a)] = row(i)[3 + D + a];
    t += fmt::format("{} {:.17g} {:.17g} {:.17g}\n", r + 1, v[0], v[1], v[2]);
  }
  return t;
}

std::string read_text(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_table(const fs::path& file, const Table& t) {
  std::string text;
  for (std::size_t k = 0; k < t.columns.size(); ++k) text += fmt::format("{}{}", k ? "," : "", t.columns[k]);
  text += "\n";
  for (const auto& row : t.rows) {
    for (std::size_t k = 0; k < row.size(); ++k) text += fmt::format("{}{}", k ? "," : "", row[k]);
    text += "\n";
  }
  write_atomically(file, text);
}

template <int D>
std::string run_dimension(const CaseDocument& doc, const CaseInfo& info, const RunOptions& o, ArchiveReader* checkpoint = nullptr) {
  Simulation<D> sim = build_simulation<D>(doc.root());
  if (o.checkpoint_minutes) sim.checkpoint_seconds = 60.0 * *o.checkpoint_minutes;
  const bool distributed = o.comm && o.comm->size() > 1;
  const bool root = !distributed || o.comm->rank() == 0;  // the rank that writes
  const std::size_t initial_particles = sim.state.particles();
  if (distributed && !checkpoint) decompose(sim, o.comm, o.grid, false);
  std::optional<ResumePoint> resume;
  std::optional<OutputState> output;
  bool finished = false;  // restored from the final checkpoint of a run that completed
  if (checkpoint) {
    resume = restore(sim, *checkpoint);
    output = OutputState::load(*checkpoint);
    checkpoint->expect_end();
    // A checkpoint holds the whole simulation, in the one-process format whatever wrote it:
    // under mpirun it is cut into this run's ranks.
    if (distributed) decompose(sim, o.comm, o.grid, true);
    finished = resume->stage + 1 == sim.stages.size() && resume->done == sim.stages.back().steps;
    // The final checkpoint comes before the diagnostics' tables and run.json: a run killed
    // between them has its results written now; one whose run.json says so is left alone.
    if (finished && read_text(o.out / "run.json").find("\"exit\": \"completed\"") != std::string::npos) {
      if (!o.quiet) fmt::print("{}: the run in {} completed at step {}; nothing to restart\n", info.name, o.out.string(), sim.step);
      return "completed";
    }
  } else if (!distributed) {
    claim_output(o.out, info.name, o.force);
  } else {  // rank 0 claims the directory; every rank stops if it could not
    std::string refused;
    if (root) {
      try {
        claim_output(o.out, info.name, o.force);
      } catch (const ConfigError& e) {
        refused = e.what();
      }
    }
    if (o.comm->any(!refused.empty())) throw ConfigError(root ? refused : "rank 0 could not claim the output directory");
  }
  const Stage& first_stage = sim.stages.front();
  JsonObject head;
  head.add("case", info.name)
      .add("version", kVersion)
      .add("case_file", doc.file())
      .add("dimension", D)
      .add("particles", std::uint64_t(initial_particles))
      .add("integrator", std::string(sim.integrator->name()))
      .add("dt", first_stage.dt);
  if (resume) head.add("restarted_at_step", sim.step);
  if (distributed) {
    JsonObject ranks;
    ranks.add("ranks", std::uint64_t(o.comm->size()))
        .add("grid", Domain<D>::name(sim.system.domain()->grid()))
        .add("checkpoints", "gathered: the whole simulation in the one-process format, cut anew after each");
    head.add("decomposition", ranks);
  }
  if (root) write_atomically(o.out / "run.json", JsonObject(head).add("exit", "running").str() + "\n");

  ArchiveWriter case_head;
  save_case(case_head, doc, info);
  OutputObserver<D> observer(o.out, o, sim.fields, sim.output, case_head.bytes(), sim.diagnostics);
  if (output) observer.restore(std::move(*output), root);
  std::optional<RankObserver<D>> ranks;
  if (distributed) ranks.emplace(observer, *o.comm, sim.diagnostics, o.interrupt);
  RunResult r;
  r.steps = sim.step;
  try {
    if (!finished) r = ranks ? run(sim, *ranks, resume) : run(sim, observer, resume);
  } catch (const OutputError& e) {
    // A write failed (a full disk, a removed directory): what was written before stays whole,
    // and run.json says why the run stopped, where it still can be written.
    JsonObject stop;
    stop.add("reason", e.what()).add("step", sim.step).add("hint", "make room or mend the directory, then spam-run --restart OUT goes on from the last checkpoint");
    try {
      write_atomically(o.out / "run.json", JsonObject(head).add("stop", stop).add("exit", "write failed").str() + "\n");
    } catch (const OutputError&) {
    }
    throw;
  } catch (const ConfigError& e) {  // found as the run went (an [output] array no frame has)
    JsonObject stop;
    stop.add("reason", e.what()).add("step", sim.step).add("hint", "mend the case file");
    write_atomically(o.out / "run.json", JsonObject(head).add("stop", stop).add("exit", "bad input").str() + "\n");
    throw;
  }
  observer.finish();
  if (sim.output.lammps_data && r.exit == "completed") {  // (every rank: the rows are gathered)
    const std::vector<double> rows = data_rows(sim);
    if (root) write_atomically(o.out / "final.data", lammps_data(sim, rows, info.name));
  }
  const std::size_t final_particles =
      distributed ? std::size_t(o.comm->sum(double(sim.system.owned(sim.state)))) : sim.state.particles();
  // The ghosts of every rank at the last rebuild, and the most on one (the halo's volume).
  const double ghosts = distributed ? o.comm->sum(double(sim.system.domain()->ghosts())) : 0.0;
  const double most_ghosts = distributed ? o.comm->max(double(sim.system.domain()->ghosts())) : 0.0;
  if (!root) return r.exit;

  // Particle-steps with the mean of the first and last counts (they differ after rezoning).
  const double particle_steps = double(r.steps) * 0.5 * double(initial_particles + final_particles);
  JsonObject energy;
  energy.add("initial_total", observer.first().total())
      .add("final_total", observer.last().total())
      .add("initial_conserved", observer.conserved(observer.first()))
      .add("final_conserved", observer.conserved(observer.last()))
      .add("max_relative_drift", observer.max_drift());
  JsonObject result = head;
  result.add("steps", r.steps)
      .add("time", sim.time)
      .add("wall_seconds", r.wall_seconds)
      .add("rate_evaluations", std::uint64_t(sim.system.evaluations()))
      .add("particle_steps_per_second", particle_steps / std::max(r.wall_seconds, 1e-9))
      .add("loop_seconds", r.loop_seconds())
      .add("loop_particle_steps_per_second", particle_steps / std::max(r.loop_seconds(), 1e-9))
      .add("neighbour_builds", std::uint64_t(sim.system.neighbours() ? sim.system.neighbours()->builds() : 0))
      .add("neighbour_sorts", std::uint64_t(sim.system.sorts()))
      .add("frames", std::uint64_t(observer.frames()))
      .add("energy", energy);
  if (const Domain<D>* domain = sim.system.domain()) {  // how evenly the ranks shared the particles, at the rebuilds
    JsonObject balance;
    balance.add("imbalance", domain->imbalance())
        .add("largest_imbalance", domain->worst_imbalance())
        .add("threshold", Domain<D>::kRebalance)
        .add("rebalances", std::uint64_t(domain->rebalances()))
        .add("ghosts", std::uint64_t(ghosts))
        .add("most_ghosts_on_a_rank", std::uint64_t(most_ghosts));
    result.add("balance", balance);
  }
  if (!sim.stage_methods.empty()) {  // each minimize stage's outcome, under its name
    JsonObject stages;
    for (const auto& [index, m] : sim.stage_methods) {
      JsonObject one;
      for (const auto& [key, value] : m->results()) one.add(key, value);
      stages.add(sim.stages[index].name, one);
    }
    result.add("minimize", stages);
  }
  for (const auto& d : sim.diagnostics) {
    for (const auto& [key, value] : d->results()) result.add(key, value);
    for (const Table& t : d->tables()) write_table(o.out / t.file, t);
  }
  if (r.stop) {
    JsonObject stop;
    stop.add("reason", r.stop->reason).add("step", r.stop->step).add("hint", r.stop->hint);
    if (r.stop->particle >= 0) stop.add("particle", std::uint64_t(r.stop->particle));
    result.add("stop", stop);
  }
  result.add("exit", r.exit);
  write_atomically(o.out / "run.json", result.str() + "\n");
  if (!o.quiet) {
    fmt::print("{}: {} after {} steps to t = {:.6g} in {:.3g} s ({:.3g} particle-steps/s)\n", info.name, r.exit, r.steps,
               sim.time, r.wall_seconds, particle_steps / std::max(r.wall_seconds, 1e-9));
    fmt::print("  particles {} -> {}; conserved energy {:.12g} -> {:.12g} (max relative drift {:.3g})\n",
               initial_particles, final_particles, observer.conserved(observer.first()),
               observer.conserved(observer.last()), observer.max_drift());
    fmt::print("  output in {}\n", o.out.string());
  }
  return r.exit;
}

}  // namespace

void claim_output(const fs::path& out, const std::string& case_name, bool force) {
  const fs::path marker = out / ".spam-run";
  std::error_code ec;
  if (fs::exists(out, ec) && !fs::is_empty(out, ec) && !force) {
    if (!fs::exists(marker)) {
      throw ConfigError(fmt::format("{}: the output directory exists and was not made by spam-run; choose another -o, or pass --force to write into it",
                                    out.string()));
    }
    std::string owner = read_text(marker);
    if (owner != case_name) {
      throw ConfigError(fmt::format("{}: holds the output of case \"{}\", not \"{}\"; choose another -o, or pass --force to overwrite it",
                                    out.string(), owner, case_name));
    }
  }
  // An earlier run's outputs go first, so that a shorter run leaves none of its frames behind
  // (the .pvd and the directory then agree): only in a directory spam-run made, and only what it
  // writes there.
  if (fs::exists(marker, ec)) {
    remove_temporaries(out);
    fs::remove_all(out / "frames", ec);
    for (const char* f : {"particles.pvd", "fields.pvd", kCheckpointFile, "thermo.csv", "run.json"}) fs::remove(out / f, ec);
  }
  fs::create_directories(out);
  write_atomically(marker, case_name);
}

std::string run_case(const CaseDocument& doc, const RunOptions& options) {
  const CaseInfo info = read_case_info(doc.root());
  switch (info.dimension) {
    case 1: return run_dimension<1>(doc, info, options);
    case 2: return run_dimension<2>(doc, info, options);
    default: return run_dimension<3>(doc, info, options);
  }
}

std::string restart_case(const fs::path& out, const RunOptions& options) {
  const fs::path file = out / kCheckpointFile;
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) {
    throw CheckpointError(fmt::format("{}: no checkpoint to restart from (a run writes one on SIGINT or SIGTERM, at the end, every "
                                      "[checkpoint] interval_steps and every 15 minutes of wall time unless told otherwise)", file.string()));
  }
  const std::string bytes = read_text(file);
  ArchiveReader r(unframe_checkpoint(bytes, file.string()), file.string());
  const CaseDocument doc = load_case_section(r);
  const CaseInfo info = read_case_info(doc.root());
  if (const std::string owner = read_text(out / ".spam-run"); owner != info.name) {
    throw CheckpointError(fmt::format("{}: the checkpoint is of case \"{}\", but the directory holds the output of \"{}\"", file.string(),
                                      info.name, owner));
  }
  // Writes that a kill cut short left their temporary files; the run writes those files anew.
  // (Under mpirun rank 0 removes them, and every rank waits for it.)
  if (!options.comm || options.comm->rank() == 0) {
    remove_temporaries(out);
    remove_temporaries(out / "frames");
  }
  if (options.comm) options.comm->any(false);
  RunOptions o = options;
  o.out = out;
  switch (info.dimension) {
    case 1: return run_dimension<1>(doc, info, o, &r);
    case 2: return run_dimension<2>(doc, info, o, &r);
    default: return run_dimension<3>(doc, info, o, &r);
  }
}

void check_checkpoint(std::string_view bytes, const std::string& source) {
  ArchiveReader r(unframe_checkpoint(bytes, source), source);
  const CaseDocument doc = load_case_section(r);
  const auto check = [&]<int D>() {
    Simulation<D> sim = build_simulation<D>(doc.root());
    restore(sim, r);
    OutputState::load(r);
    r.expect_end();
  };
  switch (read_case_info(doc.root()).dimension) {
    case 1: check.template operator()<1>(); break;
    case 2: check.template operator()<2>(); break;
    default: check.template operator()<3>(); break;
  }
}

void check_case(const CaseDocument& doc) {
  const CaseInfo info = read_case_info(doc.root());
  switch (info.dimension) {
    case 1: build_simulation<1>(doc.root()); break;
    case 2: build_simulation<2>(doc.root()); break;
    default: build_simulation<3>(doc.root()); break;
  }
}

std::vector<int> parse_grid(const std::string& text) {
  std::vector<int> grid;
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t end = std::min(text.find('x', at), text.size());
    const std::string count = text.substr(at, end - at);
    if (count.empty() || count.size() > 6 || count.find_first_not_of("0123456789") != std::string::npos || std::stoi(count) < 1) return {};
    grid.push_back(std::stoi(count));
    at = end + 1;
    if (end + 1 == text.size()) return {};  // a trailing x
  }
  return grid;
}

int domains(const std::vector<int>& grid) { return std::accumulate(grid.begin(), grid.end(), 1, std::multiplies<>()); }

}  // namespace spam::app
