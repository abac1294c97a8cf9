#pragma once
// A model is a sum of terms. Each term adds its contribution to dy/dt; a scene lists the terms
// it needs and nothing else.
#include <algorithm>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <utility>
#include <string>
#include <string_view>
#include <vector>

#include "spam/core/box.hpp"
#include "spam/core/halo.hpp"
#include "spam/core/neighbour_list.hpp"
#include "spam/core/particles.hpp"
#include "spam/core/state.hpp"

namespace spam {

template <int D>
class Term;

/// What a term sees besides the state: geometry, bookkeeping, the shared neighbour list.
template <int D>
struct Context {
  const Box<D>& box;
  const Particles& particles;
  const NeighbourList<D>* neighbours;  ///< null when no term of the model has a cutoff
  double mass;                         ///< particle mass (the paper's m, 1 in reduced units)
  double time;
  /// The conservative forces F = -grad Phi and the Laplacians grad_i^2 Phi of every particle, at
  /// this y; set only for terms whose traits say needs_forces (configurational thermostats).
  const Columns<D>* forces = nullptr;
  const std::vector<double>* laplacian = nullptr;
  /// Particles [0, owned) are this rank's own, the rest ghosts (Domain, core/domain.hpp): a term
  /// that sums over particles sums over these. Without a decomposition, every particle.
  std::size_t owned = std::size_t(-1);
  std::size_t owned_count() const { return std::min(owned, particles.size()); }
  /// The decomposition's exchange between a term's passes (core/halo.hpp); null in one process.
  Halo* halo = nullptr;
  /// Nonzero: the evaluation that a thermo row will read (System::tally_evaluations). A term
  /// that can sums its potential energy and virial beside its forces and keeps them under this
  /// stamp (Term::tallied), as LAMMPS's pair styles do on the steps its eflag and vflag ask.
  std::uint64_t tally = 0;
  /// The whole box. Under a decomposition `box` is the rank's list box, open along the cut axes
  /// (its ghosts carry shifted positions); a term that measures a particle against a fixed
  /// point (a tether's site) takes the periodic images of the whole box.
  const Box<D>* whole = nullptr;
  const Box<D>& whole_box() const { return whole ? *whole : box; }
  /// Particle i's mass: `mass`, or its own where the masses differ (Particles::mass).
  double mass_of(std::size_t i) const { return particles.mass.empty() ? mass : particles.mass[i]; }
  /// The active constraints (fixed, driven, moving: Term::prescribed_acceleration), for a term
  /// that needs the motion they impose (a wall of boundary particles, sph/boundary.hpp).
  std::span<const Term<D>* const> constraints = {};
  /// Particle i's acceleration as a constraint prescribes it at y and this time: zero where no
  /// constraint holds i.
  Vec<D> prescribed_acceleration(const State<D>& y, std::size_t i) const;
};

/// The virial of the interparticle forces, W = sum over pairs r_ij f_ij^T (r_ij = x_i - x_j, f_ij
/// the force on i from j), whose sum with sum_i m_i v_i v_i^T is the volume integral of the
/// pressure tensor (Irving & Kirkwood). Where `per_particle` is not empty (D x D entries a
/// particle, column-major), each pair also adds half of r_ij f_ij^T to both of its particles
/// (LAMMPS's compute stress/atom convention, with the sign of a pressure).
/// Where each share is also wanted where it acts (a local pressure field), `on_pair` and
/// `on_particle` see them one by one.
template <int D>
struct Virial {
  using Matrix = Eigen::Matrix<double, D, D>;
  Matrix total = Matrix::Zero();
  std::span<double> per_particle;
  std::function<void(std::size_t i, std::size_t j, const Vec<D>& r, const Matrix& w)> on_pair;
  std::function<void(std::size_t i, const Matrix& w)> on_particle;

  /// One pair's share: r = x_i - x_j, f the force on i.
  void add_pair(std::size_t i, std::size_t j, const Vec<D>& r, const Vec<D>& f) {
    const Matrix w = r * f.transpose();
    total += w;
    if (on_pair) on_pair(i, j, r, w);
    if (per_particle.empty()) return;
    Eigen::Map<Matrix>(per_particle.data() + D * D * i) += 0.5 * w;
    Eigen::Map<Matrix>(per_particle.data() + D * D * j) += 0.5 * w;
  }
  /// A particle's own share (a continuum particle's volume times its stress).
  void add_particle(std::size_t i, const Matrix& w) {
    total += w;
    if (on_particle) on_particle(i, w);
    if (!per_particle.empty()) Eigen::Map<Matrix>(per_particle.data() + D * D * i) += w;
  }
};

/// Properties the integrators need to know about a term.
/// The time-step limits of a continuum term at its last evaluation (Term::step_limits).
struct StepLimits {
  double range = 0.0;      ///< the kernel range h; 0: the term sets no step
  double signal = 0.0;     ///< max_i (c_i + |v_i|) / h
  double diffusion = 0.0;  ///< max_i (kinematic viscosity, thermal diffusivity) / h^2
};

struct TermTraits {
  bool velocity_dependent = false;  ///< dv/dt depends on v (friction, thermostats)
  bool changes_dxdt = false;        ///< dx/dt is not just v (XSPH, configurational thermostat)
  bool constraint = false;          ///< runs after all other terms and may overwrite their rates
  bool conservative = false;        ///< adds only dv/dt = -grad Phi / m; has potential_energy and add_laplacian
  bool needs_forces = false;        ///< reads Context::forces and Context::laplacian
  bool reservoir = false;           ///< stores energy in its own variables (reservoir_energy)
  bool projects = false;            ///< changes its variables after each step (after_step)
  bool unequal_masses = false;      ///< reads each particle's mass (Particles::mass): unequal masses and rezoning allowed
  bool interparticle = false;       ///< exerts forces between particles, whose virial add_virial reports
  /// Right on one rank's share of a decomposed domain (core/domain.hpp): it reads other particles
  /// only through the neighbour list, keeps per-particle data only as Term::companions, holds
  /// its variables alike on every rank, adds a particle's own rates (a body force) and sums its
  /// energy over Context::owned only, since a ghost's rates are added to its owner's.
  bool distributed = false;
};

template <int D>
class Term {
 public:
  virtual ~Term() = default;
  virtual std::string_view name() const = 0;
  virtual TermTraits traits() const { return {}; }
  /// Interaction range; a positive value makes the model build the shared neighbour list.
  virtual double cutoff() const { return 0.0; }
  /// Extra ODE variables this term carries (added to the State layout).
  virtual StateLayout variables() const { return {}; }
  /// Called once the State exists, to look up variable indices.
  virtual void bind(const State<D>&) {}
  /// Imposes the term's conditions on the initial state (e.g. fixed particles at rest).
  virtual void initialise(const Particles&, State<D>&) const {}
  /// Once before the run, with the neighbour list built for the initial state: sets variables
  /// that follow from the configuration (a continuity density from the summation density),
  /// leaving alone the fields the case's initial conditions set (`given`, by name).
  virtual void prepare(const Context<D>&, State<D>&, const std::vector<std::string>& /*given*/) const {}
  /// Adds this term's rates to dydt (dx/dt, dv/dt = force / m, field and global rates).
  virtual void add_rates(const Context<D>& c, const State<D>& y, State<D>& dydt) const = 0;
  /// After every step (before the step operations): a projection of the term's own variables
  /// that is not a rate, such as the radial return of a plastic solid onto its yield surface.
  /// Returns true if it changed y.
  virtual bool after_step(const Context<D>&, State<D>&) const { return false; }
  /// A constraint that holds particle i: the acceleration it prescribes at y and c.time (zero for
  /// particles held in place or driven at constant velocity); nothing where it does not hold i.
  virtual std::optional<Vec<D>> prescribed_acceleration(const Context<D>&, const State<D>&, std::size_t /*i*/) const { return std::nullopt; }
  /// The potential energy this term contributes (0 for kinematic or dissipative terms).
  virtual double potential_energy(const Context<D>&, const State<D>&) const { return 0.0; }
  /// Energy held by a thermostat's own variables, such that the total energy plus every
  /// reservoir is a constant of the motion (Nose-Hoover); 0 for other terms.
  /// (A function of the term's global variables, the same on every rank: it is not summed over them.)
  virtual double reservoir_energy(const Context<D>&, const State<D>&) const { return 0.0; }
  /// Conservative terms: adds grad_i^2 Phi (the Laplacian with respect to particle i's
  /// coordinates) to lap[i], for the configurational temperature (Eq. 5).
  virtual void add_laplacian(const Context<D>&, const State<D>&, std::span<double> /*lap*/) const {}
  /// Interparticle terms: adds their virial (see Virial). Forces on single
  /// particles from outside (gravity, walls, tethers, a ball) are body forces, which the local
  /// pressure tensor leaves out, as LAMMPS leaves out fix gravity's; such terms add nothing.
  /// A term whose interparticle forces have no virial yet says so (has_virial false), and the
  /// pressure diagnostic refuses the model rather than report a wrong pressure.
  virtual void add_virial(const Context<D>&, const State<D>&, Virial<D>&) const {}
  virtual bool has_virial() const { return !traits().interparticle; }
  /// The potential energy and the virial total that the evaluation stamped `stamp` summed beside
  /// the forces (Context::tally), each as potential_energy and add_virial would give them at
  /// that state to round-off; false where this term kept none for it. Only a term whose energy
  /// and virial depend on the positions alone (not on the time or the velocities) may keep them.
  virtual bool tallied(std::uint64_t /*stamp*/, double& /*energy*/, Eigen::Matrix<double, D, D>& /*virial*/) const { return false; }
  /// A particle the term finds where it must not be (past a wall, through it): its index and a
  /// description; the run stops on it. Empty when all is well.
  virtual std::optional<std::pair<std::size_t, std::string>> violation(const Context<D>&, const State<D>&) const { return {}; }
  /// The fastest signal rate the term's physics allows, max_i (c_i + |v_i|) / h for a continuum
  /// with sound speed c and kernel range h, and the particle where it is reached (-1: none):
  /// the run refuses a time step with rate dt above limits.max_courant (the CFL condition).
  virtual std::pair<double, long> signal_rate(const Context<D>&, const State<D>&) const { return {0.0, -1}; }
  /// The same at the term's last rate evaluation, where the evaluation found it at no cost of
  /// note (0: not known; the particle -1 where not known): the run checks it after every step, so
  /// that a run stops at the first step past the CFL condition, not at the next thermo row.
  virtual std::pair<double, long> evaluated_signal_rate() const { return {0.0, -1}; }
  /// What an adaptive time step (run.hpp, AdaptiveStep) asks of a continuum term at its last
  /// evaluation: the kernel range h (0: the term sets no step), the fastest signal rate
  /// max_i (c_i + |v_i|) / h and the fastest diffusion rate max_i (nu_i, D_T,i) / h^2.
  /// track_step_limits() asks the term to find the signal rate at every evaluation (a term that
  /// skips it to save time); it is called once, before the run.
  virtual StepLimits step_limits() const { return {}; }
  virtual void track_step_limits() {}
  /// Per-particle quantities that are not state variables but worth writing with every frame
  /// (a summation density, a pressure): name and one value per particle.
  virtual std::vector<std::pair<std::string, std::vector<double>>> particle_arrays(const Context<D>&, const State<D>&) const { return {}; }
  /// The uniform acceleration the term gives every particle (a gravitational field), which a
  /// body's load (the `load` diagnostic) leaves out; zero for other terms.
  virtual Vec<D> field_acceleration() const { return Vec<D>::Zero(); }
  /// Named scalars the term can report at a thermo row (a wall's heat flow), for diagnostics.
  /// A distributed term's are its totals over every rank (Context::halo's sum).
  virtual std::vector<std::pair<std::string, double>> observables(const Context<D>&, const State<D>&) const { return {}; }
  /// Particles were reordered: new index k is old perm[k]. Update any stored particle indices.
  /// After rezoning perm is a parent map (indices may repeat or be missing, the count change),
  /// given only to terms whose traits say unequal_masses.
  virtual void permute(std::span<const std::size_t>) {}
  /// Per-particle data the term keeps in the particles' order (a tether's sites), as states of
  /// as many particles (any layout; a ghost's row is zero): under a decomposition they travel
  /// with the particles (System appends them to the companions it migrates and gathers).
  virtual std::vector<State<D>*> companions() { return {}; }
};

template <int D>
Vec<D> Context<D>::prescribed_acceleration(const State<D>& y, std::size_t i) const {
  for (const Term<D>* t : constraints)
    if (const std::optional<Vec<D>> a = t->prescribed_acceleration(*this, y, i)) return *a;
  return Vec<D>::Zero();
}

}  // namespace spam
