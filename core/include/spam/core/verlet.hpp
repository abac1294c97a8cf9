#pragma once
// Velocity Verlet (Stoermer-Verlet): symplectic and time-reversible, one rate evaluation per step,
// global error O(dt^2). Only for Hamiltonian models: accelerations may depend on positions alone
// and the state may hold nothing but x and v.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "spam/core/integrator.hpp"
#include "spam/core/parallel.hpp"
#include "spam/core/simd.hpp"

namespace spam {

template <int D>
class VelocityVerlet final : public Integrator<D> {
 public:
  std::string_view name() const override { return "verlet"; }
  int evaluations_per_step() const override { return 1; }
  bool evaluates_at_end() const override { return true; }

  void check(const System<D>& s) const override {
    for (const auto& t : s.terms()) {
      const TermTraits tr = t->traits();
      const StateLayout vars = t->variables();
      if (tr.velocity_dependent || tr.changes_dxdt || !vars.fields.empty() || !vars.globals.empty()) {
        throw std::invalid_argument("integrator verlet needs a Hamiltonian model, but term " + std::string(t->name()) +
                                    " depends on velocities, changes dx/dt or carries extra variables; use leapfrog (one evaluation a step), rk4 or gear");
      }
    }
  }

  void start(System<D>& s, const State<D>& y, double t, double) override {
    a_ = y;
    s.rates(t, y, a_);
  }

  // Kick and drift in one pass over the particles, which also finds the longest drift (so that
  // the neighbour list's check is a bound, System::moved_at_most), the forces, the second kick.
  // The state is x then v (check() admits no other variables); a_'s dv/dt part holds the
  // accelerations.
  void step(System<D>& s, State<D>& y, double t, double dt) override { advance(s, y, before_, t, dt); }

  // The same step, written from `before` (y's values, handed over by a swap) into y: no copy of
  // the state is made. The second kick checks the new x and v for non-finite values and measures
  // the displacement since the neighbour build for the next step's check
  // (System::measured_displacement), so that neither needs a pass of its own.
  bool advance(System<D>& s, State<D>& y, State<D>& before, double t, double dt) override {
    std::swap(y, before);
    if (!y.same_shape(before)) y = before;  // the first step, or after a rezoning
    const std::size_t n = y.particles(), m = D * n;
    double* const x = y.data().data();
    double* const v = x + m;
    const double* const x0 = before.data().data();
    double* const a = a_.data().data() + m;
    const double drift = kick_drift(x, v, x0, x0 + m, a, n, dt);  // and a = 0, for the new forces
    s.moved_at_most(drift);
    s.accelerations(t + dt, y, a_, true);
    const double* const built = s.build_positions(n);  // after accelerations(): it may rebuild
    // The pair criterion's floors (NeighbourList::staleness): half the skin ahead (the
    // rebuild's decision) and, now, lower by 1.5 drifts, so that the bound now plus the coming
    // drift (about this one) still decides the check before the forces (moved_at_most) without
    // a pass of its own. The kick collects the particles above them only where the fastest may
    // be near half the skin (the last step's displacement ahead, grown by two drifts).
    const double half = built ? 0.5 * s.neighbours()->skin() : 0.0, low = std::max(0.0, half - 1.5 * drift);
    const bool collect = built && last_ahead_ + 2.0 * drift > half;
    const std::array<double, 2> floor2{low * low, half * half};
    Measure measure = collect ? kick_and_measure<true>(x, v, a, built, n, 0.5 * dt, floor2)
                              : kick_and_measure<false>(x, v, a, built ? built : x, n, 0.5 * dt, floor2);
    if (!std::isfinite(measure.now2)) return false;
    if (built) {
      double now = std::sqrt(measure.now2), ahead = std::sqrt(measure.ahead2);
      last_ahead_ = ahead;
      if (ahead > half) {
        // The fastest particle would pass half the skin: the pair criterion decides instead
        // (on the particles above the floors, found here or, not collected, by a pass).
        const auto vectors = [=](std::size_t i) { return displaced(x, v, a, built, i, dt); };
        const NeighbourList<D>& list = *s.neighbours();
        const std::array<double, 2> both = collect ? list.template staleness<2>({now, ahead}, {low, half}, measure.fast, vectors)
                                                   : list.template staleness<2>({now, ahead}, {low, half}, vectors);
        now = both[0];
        ahead = both[1];
        s.face_displacement(x, v, a, dt, now, ahead);  // under a decomposed domain
      }
      s.measured_displacement(now, ahead);
      measured_dt_ = dt;
    }
    return true;
  }

  // Under a decomposed domain the ghosts hold no skin to spare (Domain::coverage is half the
  // skin), so the rebuild must come before the drift that would pass it: where the second kick's
  // measurement is gone (an operation changed the velocities, as a rescaling does every step) or
  // was made for another dt (an adaptive step), the same measurement is made here, before the
  // step, from x, v and the accelerations at x. (One process rebuilds within the step instead.)
  // A measurement a checkpoint restored (its dt unknown here, 0) stands, so that the restarted
  // run rebuilds where the first did.
  void look_ahead(System<D>& s, const State<D>& y, double dt) override {
    if (!s.domain() || !a_.same_shape(y)) return;
    if (s.pending_displacement() && (dt == measured_dt_ || measured_dt_ == 0.0)) return;
    const std::size_t n = y.particles(), m = D * n;
    const double* const built = s.build_positions(n);
    if (!built) return;
    const double* const x = y.data().data();
    const double* const v = x + m;
    const double* const a = a_.data().data() + m;
    std::array<double, 3> most{0.0, 0.0, 0.0};  // squared: now, ahead, the coming drift
    for (std::size_t i = 0; i < n; ++i) {
      const auto [d2, n2] = displacements(x, v, a, built, i, dt);
      double drift2 = 0.0;
      for (int k = 0; k < D; ++k) drift2 += std::pow(dt * (v[D * i + std::size_t(k)] + 0.5 * dt * a[D * i + std::size_t(k)]), 2);
      most = {std::max(most[0], d2), std::max(most[1], n2), std::max(most[2], drift2)};
    }
    double now = std::sqrt(most[0]), ahead = std::sqrt(most[1]);
    const double half = 0.5 * s.neighbours()->skin(), low = std::max(0.0, half - 1.5 * std::sqrt(most[2]));
    if (ahead > half) {
      const auto vectors = [=](std::size_t i) { return displaced(x, v, a, built, i, dt); };
      const std::array<double, 2> both = s.neighbours()->template staleness<2>({now, ahead}, {low, half}, vectors);
      now = both[0];
      ahead = both[1];
      s.face_displacement(x, v, a, dt, now, ahead);
    }
    s.measured_displacement(now, ahead);
    measured_dt_ = dt;
  }

  void permute(std::span<const std::size_t> perm) override { a_.permute(perm); }
  std::vector<State<D>*> history(const State<D>& y) override {
    if (!a_.same_shape(y)) return {};
    return {&a_};
  }

  void sync(System<D>& s, const State<D>& y, double t, bool rates_changed) override {
    if (!rates_changed) return;
    if (!a_.same_shape(y)) a_ = y;  // the particles changed ranks (System::take_migrated)
    s.rates(t, y, a_);
  }

  void save(ArchiveWriter& w) const override { w.array(a_.data()); }
  // (A method whose stage has not begun has no accelerations yet: an empty array.)
  void load(ArchiveReader& r, const State<D>& y) override {
    const std::vector<double> a = r.array<double>("verlet accelerations");
    if (a.empty()) {
      a_ = State<D>();
      return;
    }
    if (a.size() != y.data().size()) r.fail("verlet accelerations: expected " + std::to_string(y.data().size()) + " values, found " + std::to_string(a.size()));
    a_ = y;
    std::copy(a.begin(), a.end(), a_.data().begin());
  }

 private:
  // v = v0 + dt/2 a, x = x0 + dt v for n particles (x, v and x0, v0 distinct), then a = 0 (the
  // forces at the new x are summed into it: clearing it here, where it is read anyway, spares a
  // pass of its own); returns the longest drift |dt v| (a maximum: the same for any thread count).
  // In 2D, where the five arrays outgrow the last cache level, the new x and v are streamed past
  // the caches (simd::stream): the same values, without reading the old contents of their lines
  // first, 32 of the pass's 128 bytes a particle (a plain loop of this pass on one AMD EPYC core
  // with 8 MiB of last-level cache: 8.1 -> 5.8 ns a particle at 10^6 particles; at 10^3, where
  // all stays cached, streaming would take 2.6 -> 5.7).
  static double kick_drift(double* __restrict x, double* __restrict v, const double* __restrict x0, const double* __restrict v0,
                           double* __restrict a, std::size_t n, double dt) {
    const bool aligned = (reinterpret_cast<std::uintptr_t>(x) | reinterpret_cast<std::uintptr_t>(v)) % 16 == 0;
    const bool large = 5 * D * n * sizeof(double) > simd::streaming_bytes();
    return large && aligned ? kick_drift<true>(x, v, x0, v0, a, n, dt) : kick_drift<false>(x, v, x0, v0, a, n, dt);
  }
  template <bool Stream>
  static double kick_drift(double* __restrict x, double* __restrict v, const double* __restrict x0, const double* __restrict v0,
                           double* __restrict a, std::size_t n, double dt) {
    const double h = 0.5 * dt;
    const auto one = [=](std::size_t i) {
      double d2 = 0.0;
      for (int k = 0; k < D; ++k) {
        const std::size_t c = D * i + std::size_t(k);
        v[c] = v0[c] + h * a[c];
        a[c] = 0.0;
        const double dx = dt * v[c];
        x[c] = x0[c] + dx;
        d2 += dx * dx;
      }
      return d2;
    };
    return std::sqrt(parallel_max(n, [=](std::size_t begin, std::size_t end) {
      return simd::fastest([=] {
        if constexpr (D == 2) {  // four particles in two vectors
          const double m = max_over_fours(begin, end, [=](std::size_t i, simd::Double4 (&dx)[2]) {
            for (std::size_t half = 0; half < 2; ++half) {
              const std::size_t c = 2 * i + 4 * half;
              simd::Double4 xc, vc, ac;
              std::memcpy(&xc, x0 + c, sizeof xc);
              std::memcpy(&vc, v0 + c, sizeof vc);
              std::memcpy(&ac, a + c, sizeof ac);
              std::memset(a + c, 0, sizeof ac);
              vc += h * ac;
              dx[half] = dt * vc;
              xc += dx[half];
              if constexpr (Stream) {
                simd::stream(x + c, xc);
                simd::stream(v + c, vc);
              } else {
                std::memcpy(x + c, &xc, sizeof xc);
                std::memcpy(v + c, &vc, sizeof vc);
              }
            }
          }, one);
          if constexpr (Stream) simd::stream_fence();
          return m;
        } else {
          return max_over(begin, end, one);
        }
      });
    }));
  }

  // Particle i's displacements since the build, x - built now and, after the next drift,
  // x + dt (v + dt/2 a) - built (v already kicked).
  [[gnu::always_inline]] static std::array<Vec<D>, 2> displaced(const double* x, const double* v, const double* a, const double* built,
                                                                  std::size_t i, double dt) {
    std::array<Vec<D>, 2> d;
    for (int k = 0; k < D; ++k) {
      const std::size_t c = D * i + std::size_t(k);
      d[0][k] = x[c] - built[c];
      d[1][k] = (x[c] + dt * (v[c] + 0.5 * dt * a[c])) - built[c];
    }
    return d;
  }
  // Their squares, |x - built|^2 and |x + dt (v + dt/2 a) - built|^2.
  [[gnu::always_inline]] static std::array<double, 2> displacements(const double* x, const double* v, const double* a, const double* built,
                                                                      std::size_t i, double dt) {
    std::array<double, 2> sq{0.0, 0.0};
    for (int k = 0; k < D; ++k) {
      const std::size_t c = D * i + std::size_t(k);
      const double d = x[c] - built[c], next = (x[c] + dt * (v[c] + 0.5 * dt * a[c])) - built[c];
      sq[0] += d * d;
      sq[1] += next * next;
    }
    return sq;
  }

  // What the second kick measures: the largest squared displacement since the build now and
  // after the next drift, and the particles whose displacement passes a floor (NeighbourList::
  // staleness's candidates), in increasing order.
  struct Measure {
    double now2 = 0.0, ahead2 = 0.0;
    std::vector<std::uint32_t> fast;
  };

  // v += h a for n particles; measures the largest squared displacement |x - built|^2 (computed
  // as NeighbourList::max_displacement does: the same bits), or infinity if some new x or v is
  // not finite: a chunk's sum of (x - x) + (v - v) is 0 when all are finite, NaN otherwise.
  // Second, the largest squared displacement the next step's drift will reach, x + 2h (v + h a)
  // with this step's a, if nothing changes x, v or the step in between (the decision to
  // rebuild before that step: System::measured_displacement). Third, the particles whose squared
  // displacement passes floor2[0] now or floor2[1] ahead (rare: a branch on four at once).
  template <bool Collect>
  static Measure kick_and_measure(const double* __restrict x, double* __restrict v, const double* __restrict a, const double* built,
                                  std::size_t n, double h, const std::array<double, 2>& floor2) {
    const double dt = 2.0 * h;
    const auto one = [=](std::size_t i, double& probe, double& ahead, std::vector<std::uint32_t>& fast) {
      for (int k = 0; k < D; ++k) {
        const std::size_t c = D * i + std::size_t(k);
        v[c] += h * a[c];
        probe += (x[c] - x[c]) + (v[c] - v[c]);
      }
      const auto [d2, n2] = displacements(x, v, a, built, i, dt);
      ahead = std::max(ahead, n2);
      if (Collect && (d2 > floor2[0] || n2 > floor2[1])) [[unlikely]] fast.push_back(std::uint32_t(i));
      return d2;
    };
    const auto join = [](Measure p, const Measure& q) {
      p.now2 = std::max(p.now2, q.now2);
      p.ahead2 = std::max(p.ahead2, q.ahead2);
      p.fast.insert(p.fast.end(), q.fast.begin(), q.fast.end());
      return p;
    };
    return parallel_reduce(n, [=](std::size_t begin, std::size_t end) {
      return simd::fastest([=] {
        double probe = 0.0, ahead = 0.0;
        Measure m;
        if constexpr (D == 2) {  // four particles in two vectors
          simd::Double4 probes = {}, aheads = {};
          const simd::Double4 now_floor = {floor2[0], floor2[0], floor2[0], floor2[0]};
          const simd::Double4 ahead_floor = {floor2[1], floor2[1], floor2[1], floor2[1]};
          m.now2 = max_over_fours(begin, end, [&](std::size_t i, simd::Double4 (&d)[2]) {
            simd::Double4 next[2];
            for (std::size_t half = 0; half < 2; ++half) {
              const std::size_t c = 2 * i + 4 * half;
              simd::Double4 xc, vc, ac, bc;
              std::memcpy(&xc, x + c, sizeof xc);
              std::memcpy(&vc, v + c, sizeof vc);
              std::memcpy(&ac, a + c, sizeof ac);
              std::memcpy(&bc, built + c, sizeof bc);
              vc += h * ac;
              std::memcpy(v + c, &vc, sizeof vc);
              probes += (xc - xc) + (vc - vc);
              d[half] = xc - bc;
              next[half] = (xc + dt * (vc + h * ac)) - bc;
            }
            const simd::Double4 s = simd::pair_sums(next[0] * next[0], next[1] * next[1]);
            aheads = s > aheads ? s : aheads;
            if constexpr (Collect) {
              const simd::Double4 now = simd::pair_sums(d[0] * d[0], d[1] * d[1]);
              if (const unsigned bits = simd::lanes_of(now > now_floor) | simd::lanes_of(s > ahead_floor)) [[unlikely]] {
                for (unsigned l = 0; l < 4; ++l) {
                  if (bits >> l & 1u) m.fast.push_back(std::uint32_t(i + l));
                }
              }
            }
          }, [&](std::size_t i) { return one(i, probe, ahead, m.fast); });
          probe += simd::sum(probes);
          ahead = std::max(ahead, simd::max_lane(aheads));
        } else {
          m.now2 = max_over(begin, end, [&](std::size_t i) { return one(i, probe, ahead, m.fast); });
        }
        m.ahead2 = ahead;
        if (!std::isfinite(probe)) m.now2 = m.ahead2 = std::numeric_limits<double>::infinity();
        return m;
      });
    }, join);
  }

  double measured_dt_ = 0.0;  // the dt of the last measurement ahead (look_ahead; 0: not known, not checkpointed)
  double last_ahead_ = 0.0;  // the last step's plain displacement ahead: whether to collect, which changes no result (not checkpointed)
  State<D> a_;       // rates at the current state: a_.v() are the accelerations
  State<D> before_;  // step()'s other buffer (advance()'s caller keeps its own)
};

}  // namespace spam
