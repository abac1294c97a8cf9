#pragma once
// Spatial decomposition over ranks (MPI, through Communicator): the box is cut into a grid of
// domains, one a rank: slabs where one axis is cut, bricks where several are (LAMMPS's
// `processors`). A rank's State holds the particles it owns, then its ghosts: copies of other
// ranks' particles within the halo width (cutoff + skin) of its domain, on the upper half of its
// neighbours only. Each pair across a face is therefore listed once, by the one rank that holds
// the other's particle as a ghost (the ghosts' own rows are emptied), and the force on a ghost
// goes back to its owner: the half shell of LAMMPS's newton on.
//
// The ghosts are exchanged axis by axis, one stage a cut axis. At each, a rank receives from the
// rank above on that axis its own particles and the ghosts of the earlier stages near the face
// between them, and from the rank below only the earlier stages' ghosts near that face. A ghost
// may thus come from a corner neighbour through an edge neighbour, and the offsets received are
// exactly one of each pair d, -d of the neighbours around a domain (4 of 8 in 2D, 13 of 26 in 3D).
// Forward, the stages go in order (an earlier stage's ghosts are fresh when a later one sends
// them on); reverse, in the opposite order (a ghost's rates reach the rank that sent it, and from
// there its owner).
//
// Particles change rank (migrate) only at neighbour rebuilds, when every rank also rebuilds its
// ghosts; in between, each rate evaluation refreshes the ghosts from their owners (forward) and
// adds the ghosts' rates to their owners' (reverse).
//
// Why the halo suffices: the ghosts are made anew before any particle near a face has moved
// coverage() (half the halo's margin over the cutoff; face_displacement() watches it), so a pair
// across a face within the cutoff now had its particle across the face within the halo then.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "spam/core/box.hpp"
#include "spam/core/communicator.hpp"
#include "spam/core/halo.hpp"
#include "spam/core/particles.hpp"
#include "spam/core/state.hpp"

namespace spam {

template <int D>
class Domain final : public Halo {
 public:
  /// Domains along each axis; their product is the number of ranks (1 on an axis not cut).
  using Grid = std::array<int, D>;

  /// `grid` domains along each axis, of equal width between lo and hi (the box's bounds on a
  /// periodic axis; on an open one the particles' extent, the outer domains then reaching to
  /// infinity), each at least `halo` wide on a cut axis. The halo is the pair cutoff plus a
  /// margin: at least the skin, and more where the list may be rebuilt within a step
  /// (coverage()). Throws std::invalid_argument if the grid's domains are not as many as the
  /// ranks, or too narrow for the box.
  Domain(std::shared_ptr<Communicator> comm, const Box<D>& box, const Grid& grid, const Vec<D>& lo, const Vec<D>& hi, double cutoff,
         double halo)
      : comm_(std::move(comm)), grid_(grid), cutoff_(cutoff), halo_(halo) {
    if (domains(grid_) != comm_->size()) {
      throw std::invalid_argument(fmt::format("the grid {} holds {} domains, not one for each of the {} ranks", name(grid_), domains(grid_), comm_->size()));
    }
    int rest = comm_->rank();
    for (int a = 0; a < D; ++a) {
      const int p = grid_[std::size_t(a)];
      periodic_[std::size_t(a)] = box.periodic[a];
      length_[std::size_t(a)] = box.hi[a] - box.lo[a];
      coord_[std::size_t(a)] = rest % p;  // x fastest
      rest /= p;
      std::vector<double>& cuts = cuts_[std::size_t(a)];
      if (p == 1) {
        cuts = {-std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
        continue;
      }
      const double width = (hi[a] - lo[a]) / p;
      if (!(width >= halo)) {
        throw std::invalid_argument(fmt::format("the grid {} cuts axis {} ({:.6g} long) into {} domains {:.6g} wide, narrower than cutoff + skin = {:.6g}; "
                                                "use at most {} along it",
                                                name(grid_), "xyz"[a], hi[a] - lo[a], p, width, halo,
                                                std::max(1, int(std::floor((hi[a] - lo[a]) / halo)))));
      }
      cuts.resize(std::size_t(p) + 1);
      for (int r = 0; r <= p; ++r) cuts[std::size_t(r)] = lo[a] + width * r;
      cuts.back() = hi[a];
      if (!periodic_[std::size_t(a)]) {
        cuts.front() = -std::numeric_limits<double>::infinity();
        cuts.back() = std::numeric_limits<double>::infinity();
      }
      Stage& s = stages_.emplace_back();
      s.axis = a;
      s.first = stages_.size() == 1;
    }
    for (int a = 0; a < D; ++a) {
      const int c = coord_[std::size_t(a)], p = grid_[std::size_t(a)];
      const bool wraps = periodic_[std::size_t(a)] && p > 1;
      down_[std::size_t(a)] = c > 0 ? neighbour(a, c - 1) : wraps ? neighbour(a, p - 1) : -1;
      up_[std::size_t(a)] = c + 1 < p ? neighbour(a, c + 1) : wraps ? neighbour(a, 0) : -1;
    }
  }

  /// The grid with the fewest ghosts a rank, among those whose domains are at least `halo` wide
  /// on every cut axis: the periodic axes are cut where there are any and a grid of them fits,
  /// else any axis, the length of each its period or the particles' extent. A rank's ghosts lie
  /// within the halo of its upper faces, so their number goes as the sum over the cut axes of a
  /// domain's face normal to the axis. Slabs on the highest axis count half (their ghosts follow the own
  /// particles in the neighbour list's cell order, and the list is built on its quickest path,
  /// NeighbourList::split_at): they are taken where that axis is at least half the longest,
  /// as before there were bricks. On a tie, the fewer axes cut. Throws std::invalid_argument
  /// where no grid fits.
  static Grid choose_grid(const Box<D>& box, const Vec<D>& extent, int ranks, double halo) {
    bool periodic = false;
    for (int a = 0; a < D; ++a) periodic = periodic || box.periodic[a];
    if (periodic) {
      try {
        return choose_grid(box, extent, ranks, halo, box.periodic);
      } catch (const std::invalid_argument&) {  // the periodic axes too short: any axis
      }
    }
    std::array<bool, D> every;
    every.fill(true);
    return choose_grid(box, extent, ranks, halo, every);
  }
  /// The same on the axes `cut` allows.
  static Grid choose_grid(const Box<D>& box, const Vec<D>& extent, int ranks, double halo, const std::array<bool, D>& cut) {
    Vec<D> length;
    for (int a = 0; a < D; ++a) length[a] = box.periodic[a] ? box.length()[a] : extent[a];
    Grid best{}, g{};
    double best_score = std::numeric_limits<double>::infinity();
    int best_axes = D + 1;
    const auto consider = [&] {
      double score = 0.0;
      int axes = 0;
      for (int a = 0; a < D; ++a) {
        if (g[std::size_t(a)] == 1) continue;
        if (!cut[std::size_t(a)] || !(length[a] / g[std::size_t(a)] >= halo)) return;
        double face = 1.0;
        for (int b = 0; b < D; ++b)
          if (b != a) face *= std::max(length[b], halo) / g[std::size_t(b)];
        score += face;
        ++axes;
      }
      if (axes == 1 && g[std::size_t(D - 1)] > 1) score *= 0.5;
      if (score < best_score || (score == best_score && axes < best_axes)) {
        best = g;
        best_score = score;
        best_axes = axes;
      }
    };
    // Every factorisation of `ranks` into D factors, axis x's largest first.
    const auto factor = [&](const auto& self, int a, int left) -> void {
      if (a == D - 1) {
        g[std::size_t(a)] = left;
        consider();
        return;
      }
      for (int f = left; f >= 1; --f)
        if (left % f == 0) {
          g[std::size_t(a)] = f;
          self(self, a + 1, left / f);
        }
    };
    factor(factor, 0, ranks);
    if (!std::isfinite(best_score)) {
      int most = 1;
      for (int a = 0; a < D; ++a)
        if (cut[std::size_t(a)]) most *= std::max(1, int(std::floor(length[a] / halo)));
      throw std::invalid_argument(fmt::format("{} ranks: every grid of domains on the box (lengths {}) has a cut axis whose domains are narrower than "
                                              "cutoff + skin = {:.6g}; use at most {} ranks",
                                              ranks, fmt::join(std::vector<double>(length.data(), length.data() + D), " x "), halo, most));
    }
    return best;
  }
  /// A grid as LAMMPS users write it: "2x2x1".
  static std::string name(const Grid& g) { return fmt::format("{}", fmt::join(g, "x")); }
  static int domains(const Grid& g) { return std::accumulate(g.begin(), g.end(), 1, std::multiplies<>()); }

  Communicator& comm() const { return *comm_; }
  const Grid& grid() const { return grid_; }
  /// The one axis cut (slabs), or -1 where several are.
  int slab_axis() const { return stages_.size() == 1 ? stages_.front().axis : -1; }
  std::size_t owned() const { return owned_; }
  std::size_t ghosts() const { return ghosts_; }
  /// The box the neighbour list is built in: open on the cut axes, where the ghosts stand in for
  /// the periodic images.
  Box<D> list_box(Box<D> box) const {
    for (const Stage& s : stages_) box.periodic[s.axis] = false;
    return box;
  }

  /// The rank whose domain holds the (wrapped) position x.
  int owner(const Vec<D>& x) const {
    int rank = 0;
    for (int a = D - 1; a >= 0; --a) rank = rank * grid_[std::size_t(a)] + place(a, x[a]);
    return rank;
  }

  /// The imbalance above which a rebuild moves the cuts: the most particles a rank holds over
  /// the mean (LAMMPS's `fix balance` is commonly given 1.1).
  static constexpr double kRebalance = 1.1;

  /// At a rebuild, before migrate(): where the imbalance (the most particles a rank owns over
  /// the mean) passes kRebalance, moves each cut axis's cuts to the quantiles of the particles'
  /// coordinates on it (a histogram summed over the ranks: recursive coordinate bisection in one
  /// dimension, LAMMPS's `balance shift` on a grid of bricks), each domain still at least the
  /// halo wide. Returns true if the cuts moved.
  bool balance(const State<D>& y, const Box<D>& box) {
    const int p = comm_->size();
    const double mine = double(owned_), most = comm_->max(mine), total = comm_->sum(mine);
    imbalance_ = total > 0.0 ? most / (total / p) : 1.0;
    worst_imbalance_ = std::max(worst_imbalance_, imbalance_);
    if (!(imbalance_ > kRebalance)) return false;
    bool moved = false;
    for (const Stage& s : stages_) moved = balance_axis(y, box, s.axis, total) || moved;
    if (moved) ++rebalances_;
    return moved;
  }
  /// The imbalance at the last rebuild, the largest seen at any, and the rebalances so far.
  double imbalance() const { return imbalance_; }
  double worst_imbalance() const { return worst_imbalance_; }
  std::size_t rebalances() const { return rebalances_; }
  /// A domain cut anew from the whole simulation (at a checkpoint) goes on from `old`'s largest
  /// imbalance and count of rebalances.
  void carry_statistics(const Domain& old) {
    worst_imbalance_ = std::max(worst_imbalance_, old.worst_imbalance_);
    rebalances_ += old.rebalances_;
  }

  /// From a state every rank holds whole (built the same on each): keeps this rank's particles.
  void distribute(State<D>& y, Particles& p, const Box<D>& box, std::span<State<D>* const> companions = {}) {
    std::vector<std::size_t> mine;
    for (std::size_t i = 0; i < y.particles(); ++i)
      if (owner(box.wrap(y.x().col(Eigen::Index(i)))) == comm_->rank()) mine.push_back(i);
    y = select(y, mine);
    p = select(p, mine);
    for (State<D>* c : companions) *c = select(*c, mine);
    owned_ = y.particles();
    drop_ghosts();
  }

  /// At a rebuild: drops the ghosts, wraps the positions into the box, and sends each particle
  /// that has left the domain to the rank that now owns it (which appends it to its own), with
  /// its rows of the `companions` (states of as many particles, of any layout: an integrator's
  /// per-particle history, a diagnostic's or a term's per-particle data).
  void migrate(State<D>& y, Particles& p, const Box<D>& box, std::span<State<D>* const> companions = {}) {
    const int ranks = comm_->size(), me = comm_->rank();
    const std::size_t row = width(y), record = row + bookkeeping(p) + widths(companions);
    std::vector<std::vector<double>> out;
    out.resize(std::size_t(ranks));
    std::vector<std::size_t> stay;
    auto x = y.x();
    for (std::size_t i = 0; i < owned_; ++i) {
      x.col(Eigen::Index(i)) = box.wrap(x.col(Eigen::Index(i)));
      const int to = owner(x.col(Eigen::Index(i)));
      if (to == me) {
        stay.push_back(i);
        continue;
      }
      pack(y, p, i, -1, 0.0, out[std::size_t(to)]);
      for (const State<D>* c : companions) pack_row(*c, i, out[std::size_t(to)]);
    }
    const std::vector<std::vector<double>> in = comm_->all_to_all(out);
    std::size_t arriving = 0;
    for (const auto& v : in) arriving += v.size() / record;
    State<D> next = select(y, stay, arriving);
    Particles q = select(p, stay, arriving);
    std::vector<State<D>> kept;
    for (const State<D>* c : companions) kept.push_back(select(*c, stay, arriving));
    std::size_t k = stay.size();
    for (const auto& v : in) {
      for (std::size_t at = 0; at < v.size(); at += record, ++k) {
        unpack(v.data() + at, next, q, k);
        const double* b = v.data() + at + row + bookkeeping(p);
        for (State<D>& c : kept) b = unpack_row(b, c, k);
      }
    }
    y = std::move(next);
    p = std::move(q);
    for (std::size_t c = 0; c < kept.size(); ++c) *companions[c] = std::move(kept[c]);
    owned_ = y.particles();
    drop_ghosts();
  }

  /// Undoes distribute() (collective): every rank's own particles on every rank, in the order of
  /// their ids, into y, p and the companions (the ghosts dropped; the globals are every rank's
  /// alike). This domain is then spent.
  void gather_whole(State<D>& y, Particles& p, std::span<State<D>* const> companions = {}) {
    const std::size_t row = width(y), head = row + bookkeeping(p), record = head + widths(companions);
    std::vector<double> mine;
    mine.reserve(owned_ * record);
    for (std::size_t i = 0; i < owned_; ++i) {
      pack(y, p, i, -1, 0.0, mine);
      for (const State<D>* c : companions) pack_row(*c, i, mine);
    }
    const std::vector<std::vector<double>> all = comm_->all_to_all(std::vector<std::vector<double>>(std::size_t(comm_->size()), mine));
    std::vector<const double*> records;
    for (const auto& from : all)
      for (std::size_t at = 0; at + record <= from.size(); at += record) records.push_back(from.data() + at);
    std::sort(records.begin(), records.end(), [&](const double* a, const double* b) { return a[row] < b[row]; });  // by id
    const std::size_t n = records.size();
    State<D> whole = select(y, {}, n);
    Particles q = select(p, {}, n);
    std::vector<State<D>> kept;
    for (const State<D>* c : companions) kept.push_back(select(*c, {}, n));
    for (std::size_t k = 0; k < n; ++k) {
      unpack(records[k], whole, q, k);
      const double* b = records[k] + head;
      for (State<D>& c : kept) b = unpack_row(b, c, k);
    }
    y = std::move(whole);
    p = std::move(q);
    for (std::size_t c = 0; c < kept.size(); ++c) *companions[c] = std::move(kept[c]);
    owned_ = 0;
    drop_ghosts();
  }

  /// After migrate() and any reordering of the owned particles: appends the ghosts, stage by
  /// stage (the file's head), each shifted by a period where it crosses the box's face, and notes
  /// which of this rank's particles (own, or an earlier stage's ghosts) it sends on.
  /// The companions get zero rows for the ghosts (whose history their owners keep).
  void add_ghosts(State<D>& y, Particles& p, std::span<State<D>* const> companions = {}) {
    drop_ghosts();
    const std::size_t record = width(y) + bookkeeping(p);
    for (Stage& s : stages_) {
      const int a = s.axis;
      const std::size_t n = y.particles(), c = std::size_t(coord_[std::size_t(a)]);
      const double lower = cuts_[std::size_t(a)][c], upper = cuts_[std::size_t(a)][c + 1];
      const bool bottom = c == 0, top = int(c) + 1 == grid_[std::size_t(a)];  // this domain's place on the axis
      s.down_shift = bottom && periodic_[std::size_t(a)] ? length_[std::size_t(a)] : 0.0;  // seen from the top domain, above it
      s.up_shift = top && periodic_[std::size_t(a)] ? -length_[std::size_t(a)] : 0.0;
      std::vector<double> down, up, from_up, from_down;
      if (down_[std::size_t(a)] >= 0) {
        for (std::size_t i = 0; i < n; ++i)
          if (y.x()(a, Eigen::Index(i)) < lower + halo_) {
            s.to_down.push_back(i);
            pack(y, p, i, a, s.down_shift, down);
          }
      }
      if (!s.first && up_[std::size_t(a)] >= 0) {
        for (std::size_t i = owned_; i < n; ++i)
          if (y.x()(a, Eigen::Index(i)) > upper - halo_) {
            s.to_up.push_back(i);
            pack(y, p, i, a, s.up_shift, up);
          }
      }
      comm_->shift(down_[std::size_t(a)], down, up_[std::size_t(a)], from_up);
      if (!s.first) comm_->shift(up_[std::size_t(a)], up, down_[std::size_t(a)], from_down);
      const std::size_t above = from_up.size() / record, below = from_down.size() / record;
      std::vector<std::size_t> all(n);
      std::iota(all.begin(), all.end(), std::size_t{0});
      State<D> next = select(y, all, above + below);
      Particles q = select(p, all, above + below);
      for (State<D>* comp : companions) *comp = select(*comp, all, above + below);
      for (std::size_t k = 0; k < above; ++k) {
        unpack(from_up.data() + k * record, next, q, n + k);
        s.from_up.push_back(n + k);
      }
      for (std::size_t k = 0; k < below; ++k) {
        unpack(from_down.data() + k * record, next, q, n + above + k);
        s.from_down.push_back(n + above + k);
      }
      y = std::move(next);
      p = std::move(q);
      ghosts_ += above + below;
    }
  }

  /// Once the own particles are in their final order at a rebuild: their positions, from which
  /// face_displacement() measures.
  void mark_positions(const State<D>& y) {
    x_at_ghosts_.assign(y.x().data(), y.x().data() + D * owned_);
  }

  /// The face above this rank's domain on the slabs' axis (infinite for the last slab of an open
  /// axis): its ghosts lie at or above it, its own particles below it at a rebuild.
  double upper_face() const {
    const int a = slab_axis();
    return cuts_[std::size_t(a)][std::size_t(coord_[std::size_t(a)]) + 1];
  }
  /// The local particles were reordered (new k = old perm[k]).
  void reorder(std::span<const std::size_t> perm) {
    inverse_.resize(perm.size());
    for (std::size_t k = 0; k < perm.size(); ++k) inverse_[perm[k]] = k;
    for (Stage& s : stages_)
      for (std::vector<std::size_t>* list : s.lists())
        for (std::size_t& i : *list) i = inverse_[i];
  }
  /// Whether the ghosts are the last particles, [owned, owned + ghosts), as the rest of the
  /// engine takes them to be.
  bool ghosts_last() const {
    for (const Stage& s : stages_)
      for (const std::vector<std::size_t>* list : {&s.from_up, &s.from_down})
        if (!std::all_of(list->begin(), list->end(), [&](std::size_t i) { return i >= owned_; })) return false;
    return true;
  }
  /// The permutation (new k = old perm[k]) that puts the own particles first and the ghosts after
  /// them, each in their present order.
  std::vector<std::size_t> own_first(std::size_t n) const {
    std::vector<bool> ghost(n, false);
    for (const Stage& s : stages_)
      for (const std::vector<std::size_t>* list : {&s.from_up, &s.from_down})
        for (const std::size_t i : *list) ghost[i] = true;
    std::vector<std::size_t> perm;
    perm.reserve(n);
    for (std::size_t i = 0; i < n; ++i)
      if (!ghost[i]) perm.push_back(i);
    for (std::size_t i = 0; i < n; ++i)
      if (ghost[i]) perm.push_back(i);
    return perm;
  }

  /// How far a particle near a face may move between rebuilds of the ghosts: half the halo's
  /// margin over the cutoff. A pair across a face within the cutoff then has both particles
  /// within cutoff + coverage() of it, and the one across was within the halo at the rebuild.
  double coverage() const { return 0.5 * (halo_ - cutoff_); }
  /// The largest displacement since the ghosts were made (mark_positions()) of the own particles
  /// now within cutoff + coverage() of a face between domains, now and after a drift to
  /// x + dt (v + dt/2 a) (a, v may be null: none). The neighbour criterion that lets one particle
  /// pass half the skin while no pair it left out closed in (NeighbourList::staleness) sees only
  /// this rank's particles; near a face it is not enough, since a particle beyond the halo of
  /// the rank across may have come near. This, at most coverage(), and the criterion on each
  /// rank together keep every pair listed.
  std::array<double, 2> face_displacement(const double* x, const double* v, const double* a, double dt) const {
    const double* const built = x_at_ghosts_.data();
    const double band = cutoff_ + coverage();
    const auto near = [&](const auto& q) {
      for (const Stage& s : stages_) {
        const std::size_t c = std::size_t(coord_[std::size_t(s.axis)]);
        const std::vector<double>& cuts = cuts_[std::size_t(s.axis)];
        if (std::abs(q(s.axis) - cuts[c]) <= band || std::abs(q(s.axis) - cuts[c + 1]) <= band) return true;
      }
      return false;
    };
    std::array<double, 2> most{0.0, 0.0};
    for (std::size_t i = 0; i < owned_; ++i) {
      const double* const xi = x + D * i;
      const auto now_at = [&](int k) { return xi[k]; };
      const auto next_at = [&](int k) { return xi[k] + dt * (v[D * i + std::size_t(k)] + 0.5 * dt * a[D * i + std::size_t(k)]); };
      // Near a face now, or after the drift: a particle that enters the band within the step
      // counts ahead, so that the rebuild comes before it is there.
      const bool now_near = near(now_at), next_near = v && near(next_at);
      if (!now_near && !next_near) continue;
      double now = 0.0, ahead = 0.0;
      for (int k = 0; k < D; ++k) {
        const std::size_t e = D * i + std::size_t(k);
        const double d = x[e] - built[e];
        const double next = v ? next_at(k) - built[e] : d;
        now += d * d;
        ahead += next * next;
      }
      most = {std::max(most[0], now_near ? now : 0.0), std::max(most[1], ahead)};
    }
    return {std::sqrt(most[0]), std::sqrt(most[1])};
  }

  /// Before a rate evaluation: the ghosts' positions, velocities and fields from their owners,
  /// stage by stage. (The ghost entries of a state are a cache of other ranks' particles; this
  /// is what writes them.)
  void forward(State<D>& y) {
    const std::size_t fields = y.layout().fields.size(), record = 2 * D + fields, n = y.particles();
    double* const s = y.data().data();
    for (const Stage& st : stages_) {
      exchange_forward(st, record, [&](std::size_t i, double shift, double* b) {
        for (int a = 0; a < D; ++a) {
          b[a] = s[D * i + std::size_t(a)] + (a == st.axis ? shift : 0.0);
          b[D + a] = s[D * n + D * i + std::size_t(a)];
        }
        for (std::size_t f = 0; f < fields; ++f) b[2 * D + f] = y.field(f)[i];
      }, [&](std::size_t i, const double* b) {
        for (int a = 0; a < D; ++a) {
          s[D * i + std::size_t(a)] = b[a];
          s[D * n + D * i + std::size_t(a)] = b[D + a];
        }
        for (std::size_t f = 0; f < fields; ++f) y.field(f)[i] = b[2 * D + f];
      });
    }
  }

  /// After a rate evaluation: adds the ghosts' accelerations and field rates to their owners'
  /// and clears every ghost entry of dydt, stage by stage in reverse. Given the state y (a model
  /// whose dx/dt is not v alone: XSPH, shifting), also each ghost's dx/dt - v, what the pairs
  /// added to its drift.
  void reverse(State<D>& dydt, const State<D>* y = nullptr) {
    const std::size_t fields = dydt.layout().fields.size(), drift = y ? D : 0, record = D + fields + drift, n = dydt.particles();
    double* const r = dydt.data().data();
    for (auto st = stages_.rbegin(); st != stages_.rend(); ++st) {
      exchange_reverse(*st, record, [&](std::size_t i, double* b) {
        for (int a = 0; a < D; ++a) {
          b[a] = r[D * n + D * i + std::size_t(a)];
          if (y) b[D + fields + std::size_t(a)] = r[D * i + std::size_t(a)] - y->v()(a, Eigen::Index(i));
          r[D * n + D * i + std::size_t(a)] = 0.0;
          r[D * i + std::size_t(a)] = 0.0;
        }
        for (std::size_t f = 0; f < fields; ++f) {
          b[D + f] = dydt.field(f)[i];
          dydt.field(f)[i] = 0.0;
        }
      }, [&](std::size_t i, const double* b) {
        for (int a = 0; a < D; ++a) r[D * n + D * i + std::size_t(a)] += b[a];
        for (std::size_t f = 0; f < fields; ++f) dydt.field(f)[i] += b[D + f];
        for (std::size_t a = 0; a < drift; ++a) r[D * i + a] += b[D + fields + a];
      });
    }
  }

  /// Adds each ghost's `width` values to its owner's and clears the ghost's (the Laplacians of
  /// the configurational temperature; a pair sum of a term's first pass).
  void reverse(std::span<double> values, std::size_t width) override {
    for (auto st = stages_.rbegin(); st != stages_.rend(); ++st) {
      exchange_reverse(*st, width, [&](std::size_t i, double* b) {
        for (std::size_t c = 0; c < width; ++c) {
          b[c] = values[i * width + c];
          values[i * width + c] = 0.0;
        }
      }, [&](std::size_t i, const double* b) {
        for (std::size_t c = 0; c < width; ++c) values[i * width + c] += b[c];
      });
    }
  }
  /// Writes each ghost's `width` values from its owner's (a completed pair sum).
  void forward(std::span<double> values, std::size_t width) override {
    for (const Stage& st : stages_) {
      exchange_forward(st, width, [&](std::size_t i, double, double* b) {
        for (std::size_t c = 0; c < width; ++c) b[c] = values[i * width + c];
      }, [&](std::size_t i, const double* b) {
        for (std::size_t c = 0; c < width; ++c) values[i * width + c] = b[c];
      });
    }
  }
  double max(double v) override { return comm_->max(v); }
  void sum(std::span<double> values) override { comm_->sum(values); }

 private:
  // One cut axis's exchange. Its particles sent, by index into the rank's state (own particles,
  // or ghosts of an earlier stage), and where the ghosts it received are.
  struct Stage {
    int axis = 0;
    bool first = false;  // the first stage: no earlier ghosts, so none sent up (every rank skips that message)
    std::vector<std::size_t> to_down;    // own and earlier ghosts near the lower face: the rank below's ghosts from above
    std::vector<std::size_t> to_up;      // earlier ghosts near the upper face: the rank above's ghosts from below
    std::vector<std::size_t> from_up;    // the ghosts received from the rank above, in its order
    std::vector<std::size_t> from_down;  // those from the rank below
    double down_shift = 0.0, up_shift = 0.0;  // on the axis: a period where the face crossed is the box's
    std::array<std::vector<std::size_t>*, 4> lists() { return {&to_down, &to_up, &from_up, &from_down}; }
  };

  // Forward through one stage: `pack(i, shift, record)` each particle sent, in both directions;
  // `unpack(i, record)` each ghost received.
  template <class Pack, class Unpack>
  void exchange_forward(const Stage& s, std::size_t record, Pack&& pack_one, Unpack&& unpack_one) {
    const std::size_t a = std::size_t(s.axis);
    for (const bool downwards : {true, false}) {
      if (!downwards && s.first) break;  // nothing goes up at the first stage, on any rank
      const std::vector<std::size_t>& send = downwards ? s.to_down : s.to_up;
      const std::vector<std::size_t>& into = downwards ? s.from_up : s.from_down;
      const double shift = downwards ? s.down_shift : s.up_shift;
      buffer_.resize(send.size() * record);
      for (std::size_t k = 0; k < send.size(); ++k) pack_one(send[k], shift, buffer_.data() + k * record);
      incoming_.resize(into.size() * record);
      comm_->shift(downwards ? down_[a] : up_[a], buffer_, downwards ? up_[a] : down_[a], incoming_);
      for (std::size_t k = 0; k < into.size(); ++k) unpack_one(into[k], incoming_.data() + k * record);
    }
  }
  // Reverse through one stage: `take(i, record)` each ghost's values (clearing them), back to the
  // rank that sent it; `add(i, record)` each arriving to the particle it was sent from.
  template <class Take, class Add>
  void exchange_reverse(const Stage& s, std::size_t record, Take&& take, Add&& add) {
    const std::size_t a = std::size_t(s.axis);
    for (const bool upwards : {true, false}) {
      if (!upwards && s.first) break;  // nothing came from below at the first stage
      const std::vector<std::size_t>& ghosts = upwards ? s.from_up : s.from_down;
      const std::vector<std::size_t>& sent = upwards ? s.to_down : s.to_up;
      buffer_.resize(ghosts.size() * record);
      for (std::size_t k = 0; k < ghosts.size(); ++k) take(ghosts[k], buffer_.data() + k * record);
      incoming_.resize(sent.size() * record);
      comm_->shift(upwards ? up_[a] : down_[a], buffer_, upwards ? down_[a] : up_[a], incoming_);
      for (std::size_t k = 0; k < sent.size(); ++k) add(sent[k], incoming_.data() + k * record);
    }
  }
  void drop_ghosts() {
    ghosts_ = 0;
    for (Stage& s : stages_)
      for (std::vector<std::size_t>* list : s.lists()) list->clear();
  }
  // The rank at place c on axis a, this rank's on the others.
  int neighbour(int a, int c) const {
    Grid at = coord_;
    at[std::size_t(a)] = c;
    int rank = 0;
    for (int b = D - 1; b >= 0; --b) rank = rank * grid_[std::size_t(b)] + at[std::size_t(b)];
    return rank;
  }
  // The place on axis a of the domain holding coordinate q.
  int place(int a, double q) const {
    const std::vector<double>& cuts = cuts_[std::size_t(a)];
    return int(std::upper_bound(cuts.begin() + 1, cuts.end() - 1, q) - (cuts.begin() + 1));
  }
  // balance() on one cut axis.
  bool balance_axis(const State<D>& y, const Box<D>& box, int axis, double total) {
    const int p = grid_[std::size_t(axis)];
    const bool periodic = periodic_[std::size_t(axis)];
    // The coordinates' range: the box on a periodic axis, else the particles' extent.
    double lo = box.lo[axis], hi = box.hi[axis];
    if (!periodic) {
      std::array<double, 2> ends{-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
      for (std::size_t i = 0; i < owned_; ++i) {
        const double q = y.x()(axis, Eigen::Index(i));
        ends = {std::max(ends[0], -q), std::max(ends[1], q)};
      }
      comm_->max(ends);
      lo = -ends[0];
      hi = ends[1];
    }
    if (!(hi > lo)) return false;
    // 256 bins a domain: the cuts within 1/256 of a domain's share of their quantiles.
    const std::size_t bins = 256 * std::size_t(p);
    std::vector<double> count(bins, 0.0);
    const double per = double(bins) / (hi - lo);
    for (std::size_t i = 0; i < owned_; ++i) {
      const double q = periodic ? box.wrap(y.x().col(Eigen::Index(i)))[axis] : y.x()(axis, Eigen::Index(i));
      count[std::min(bins - 1, std::size_t(std::max(0.0, (q - lo) * per)))] += 1.0;
    }
    comm_->sum(count);
    std::vector<double> cuts = cuts_[std::size_t(axis)];
    double below = 0.0;
    std::size_t b = 0;
    for (int r = 1; r < p; ++r) {
      const double target = total * r / p;
      while (b < bins && below + count[b] < target) below += count[b++];
      const double within = b < bins && count[b] > 0.0 ? (target - below) / count[b] : 0.0;  // linear within the bin
      cuts[std::size_t(r)] = lo + (double(b) + within) / per;
    }
    // Every domain at least the halo wide (the outer domains of an open axis are unbounded).
    for (int r = 1; r < p; ++r) {
      if (r > 1 || periodic) cuts[std::size_t(r)] = std::max(cuts[std::size_t(r)], cuts[std::size_t(r) - 1] + halo_);
    }
    for (int r = p - 1; r >= 1; --r) {
      if (r < p - 1 || periodic) cuts[std::size_t(r)] = std::min(cuts[std::size_t(r)], cuts[std::size_t(r) + 1] - halo_);
    }
    for (int r = 0; r < p; ++r) {
      const bool unbounded = !periodic && (r == 0 || r == p - 1);
      if (!unbounded && !(cuts[std::size_t(r) + 1] - cuts[std::size_t(r)] >= halo_ * (1.0 - 1e-12))) return false;  // no room: keep the cuts
    }
    cuts_[std::size_t(axis)] = cuts;
    return true;
  }

  // One particle as doubles: x (shifted by `shift` on `axis`, if any), v, fields, id, group.
  void pack(const State<D>& y, const Particles& p, std::size_t i, int axis, double shift, std::vector<double>& out) const {
    for (int a = 0; a < D; ++a) out.push_back(y.x()(a, Eigen::Index(i)) + (a == axis ? shift : 0.0));
    for (int a = 0; a < D; ++a) out.push_back(y.v()(a, Eigen::Index(i)));
    for (std::size_t f = 0; f < y.layout().fields.size(); ++f) out.push_back(y.field(f)[i]);
    out.push_back(double(p.id[i]));  // exact: ids stay far below 2^53
    out.push_back(double(p.group[i]));
    if (!p.mass.empty()) out.push_back(p.mass[i]);
  }
  // The doubles of a particle's record after its state: id, group and, where masses differ, its
  // mass (every rank holds masses or none, as every rank built the whole case).
  static std::size_t bookkeeping(const Particles& p) { return p.mass.empty() ? 2 : 3; }
  // The doubles of a particle's row of a state (x, v, fields), and of the companions' rows.
  static std::size_t width(const State<D>& c) { return 2 * D + c.layout().fields.size(); }
  static std::size_t widths(std::span<State<D>* const> companions) {
    std::size_t w = 0;
    for (const State<D>* c : companions) w += width(*c);
    return w;
  }
  // Particle i's row of a companion state as doubles, and back (returning the next row's start).
  static void pack_row(const State<D>& c, std::size_t i, std::vector<double>& out) {
    for (int a = 0; a < D; ++a) out.push_back(c.x()(a, Eigen::Index(i)));
    for (int a = 0; a < D; ++a) out.push_back(c.v()(a, Eigen::Index(i)));
    for (std::size_t f = 0; f < c.layout().fields.size(); ++f) out.push_back(c.field(f)[i]);
  }
  static const double* unpack_row(const double* b, State<D>& c, std::size_t i) {
    for (int a = 0; a < D; ++a) c.x()(a, Eigen::Index(i)) = b[a];
    for (int a = 0; a < D; ++a) c.v()(a, Eigen::Index(i)) = b[D + a];
    for (std::size_t f = 0; f < c.layout().fields.size(); ++f) c.field(f)[i] = b[2 * D + f];
    return b + width(c);
  }
  static void unpack(const double* b, State<D>& y, Particles& p, std::size_t i) {
    for (int a = 0; a < D; ++a) y.x()(a, Eigen::Index(i)) = b[a];
    for (int a = 0; a < D; ++a) y.v()(a, Eigen::Index(i)) = b[D + a];
    const std::size_t fields = y.layout().fields.size();
    for (std::size_t f = 0; f < fields; ++f) y.field(f)[i] = b[2 * D + f];
    p.id[i] = std::int64_t(b[2 * D + fields]);
    p.group[i] = std::uint8_t(b[2 * D + fields + 1]);
    if (!p.mass.empty()) p.mass[i] = b[2 * D + fields + 2];
  }
  // The particles `keep` of y, in that order, then `extra` zeroed ones; the globals kept.
  static State<D> select(const State<D>& y, const std::vector<std::size_t>& keep, std::size_t extra = 0) {
    State<D> out(keep.size() + extra, y.layout());
    for (std::size_t k = 0; k < keep.size(); ++k) {
      out.x().col(Eigen::Index(k)) = y.x().col(Eigen::Index(keep[k]));
      out.v().col(Eigen::Index(k)) = y.v().col(Eigen::Index(keep[k]));
      for (std::size_t f = 0; f < y.layout().fields.size(); ++f) out.field(f)[k] = y.field(f)[keep[k]];
    }
    std::copy(y.globals().begin(), y.globals().end(), out.globals().begin());
    return out;
  }
  static Particles select(const Particles& p, const std::vector<std::size_t>& keep, std::size_t extra = 0) {
    Particles out;
    out.group_names = p.group_names;
    out.id.resize(keep.size() + extra);
    out.group.resize(keep.size() + extra);
    if (!p.mass.empty()) out.mass.resize(keep.size() + extra);
    for (std::size_t k = 0; k < keep.size(); ++k) {
      out.id[k] = p.id[keep[k]];
      out.group[k] = p.group[keep[k]];
      if (!p.mass.empty()) out.mass[k] = p.mass[keep[k]];
    }
    return out;
  }

  std::shared_ptr<Communicator> comm_;
  Grid grid_;                         // domains along each axis
  Grid coord_{};                      // this rank's place on each axis (rank = x + gx (y + gy z))
  std::array<int, D> down_{}, up_{};  // the ranks below and above on each axis (-1: none, an open axis's end or an axis not cut)
  std::array<bool, D> periodic_{};
  std::array<double, D> length_{};    // the box's periods
  double cutoff_, halo_;
  std::array<std::vector<double>, D> cuts_;  // on axis a, place c holds [cuts_[a][c], cuts_[a][c + 1])
  std::vector<Stage> stages_;         // one a cut axis, in the order of the axes
  std::size_t owned_ = 0, ghosts_ = 0;
  std::vector<std::size_t> inverse_;  // reorder()'s scratch
  std::vector<double> x_at_ghosts_;   // the own particles' positions when the ghosts were made
  std::vector<double> buffer_, incoming_;
  double imbalance_ = 1.0, worst_imbalance_ = 1.0;
  std::size_t rebalances_ = 0;
};

}  // namespace spam
