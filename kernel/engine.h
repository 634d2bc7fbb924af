// The DEM engine: particles, their contacts and the walls, advanced by explicit central
// differences (leapfrog) with PFC's local non-viscous damping.
//
// Step order, written once in Engine::Step():
//   1. rebuild the contact list if any particle or wall may have moved more than the skin allows;
//   2. pass 1: every pair's contact force (in parallel, into a pair-indexed array);
//   3. pass 2: every particle sums its pairs in a fixed order, adds wall contacts and gravity,
//      applies local damping and integrates (in parallel, one particle per iteration);
//   4. wall tallies are summed in particle order and the walls move.
// No floating-point value depends on the thread count: there are no atomics and no reductions
// over floating-point sums in parallel.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

#include "kernel/contact/linear_contact.h"
#include "kernel/contact/undamped_pair_kernel.h"
#include "kernel/core/simd_path.h"
#include "kernel/core/vec3.h"
#include "kernel/neighbor/cell_grid.h"
#include "kernel/neighbor/contact_list.h"
#include "kernel/state/particle_split.h"
#include "kernel/state/particles.h"
#include "kernel/wall/wall_set.h"
#include "kernel/wall/walls.h"

namespace triaxcal::kernel {

struct EngineOptions {
  // Time step as a fraction of the critical estimate CriticalTimeStep() (docs/paper_facts.md,
  // "Scale of one simulated test", with rotation), which counts one contact; 0.32 leaves room for
  // the several a particle carries: on the paper-size sample (kn/ks 1.33) it is 0.47 of the contact
  // network's stability limit, the step the earlier 0.2 of the rotation-blind estimate took (the
  // guard refuses above 0.9 of it, kernel/measure/stability.h).
  double time_step_safety = 0.32;
  // Fixed time step, s; 0 = safety * critical. A value above critical is refused.
  double time_step = 0.0;
  // Verlet skin, m: pairs closer than this (surface to surface) are listed. Larger skins mean
  // fewer rebuilds but more listed pairs that do not touch.
  double skin = 0.15e-3;
  // Local damping coefficient alpha (PFC), 0 <= alpha < 1.
  double local_damping = 0.7;
  // Body force per unit mass, m/s^2.
  Vec3 gravity;
  // Sort particles into cell order at rebuilds (memory locality); results differ only by the
  // order of floating-point sums.
  bool reorder_particles = true;
  // OpenMP threads; 0 = omp_get_max_threads().
  int threads = 0;

  void Validate() const;  // Throws ConfigError naming the field, its value and the allowed range.
};

// Particle-particle contact law and bonds.
struct ContactModel {
  LinearContactParams linear;
  BondStrength bond;
  void Validate() const;
};

// Wall-clock seconds spent in each part of the step (omp_get_wtime).
struct StepTiming {
  double neighbor_s = 0.0;
  double contact_s = 0.0;
  double integrate_s = 0.0;  // pass 2, wall contacts and tallies included
  double other_s = 0.0;      // wall motion
  long rebuilds = 0;
};

// One contact's shear spring, by the particles' stable ids: the shear force on `first`, N, and
// its rolling spring, the rolling moment on `first`, N m (0 without rolling friction).
struct ShearSpring {
  std::int32_t first = 0, second = 0;
  Vec3 force;
  Vec3 rolling_moment;
};

class Engine {
 public:
  Engine(const EngineOptions& options, const ContactModel& model);

  // Adds a sphere at rest; returns its stable id. radius m, density kg/m^3 (checked > 0).
  std::int32_t AddParticle(const Vec3& position, double radius, double density);
  // Adds walls; returns the wall's index among walls of its kind. At most 8 walls in all.
  int AddPlane(const PlaneWall& wall);
  int AddCylinder(const CylinderWall& wall);

  // Advances one time step (see the file comment for the order).
  void Step();
  void Run(long steps) {
    for (long s = 0; s < steps; ++s) Step();
  }

  // Critical time step estimate, s: 1 / omega of the fastest one-contact mode of any current
  // particle with the particle law or any wall's law, rotation included: sqrt(m / k) with
  // k = max(kn, (1 + m r^2 / I) ks), i.e. max(kn, 3.5 ks) for a solid sphere (the derivation
  // is in engine.cpp). It counts one contact only: the network limit of several
  // (kernel/measure/stability.h) is lower. Infinite without particles.
  double CriticalTimeStep() const;
  // The overlap a Hertz-Mindlin law's critical step takes at least, as a fraction of the
  // particle's radius (CriticalTimeStep): with G = 100 MPa the paper's sample overlaps by ~2-4 %
  // at 100-300 kPa.
  static constexpr double kHertzReferenceOverlap = 0.05;
  // The largest overlap of any listed pair (if the list is current) or wall contact now, m.
  double LargestOverlap() const;
  // The step in use; fixed at the first Step() or by SetTimeStep()/ResetTimeStep().
  double time_step() const { return time_step_; }
  // Sets the step, s; throws ConfigError if it is not in (0, critical].
  void SetTimeStep(double dt);
  // Re-derives the step from the options and the current particles.
  void ResetTimeStep();

  // Installs bonds at every listed pair whose gap (distance - r_i - r_j) is at most `max_gap`, m.
  // Returns the number of bonds installed. Requires a current contact list (call after a Step).
  long InstallBonds(double max_gap);

  // The shear springs of the touching pairs, by the particles' stable ids (force on `first`),
  // and their restoration into a rebuilt engine: a packing that keeps them rebuilds as it was,
  // not with every tangential force released (kernel/protocol/sample_preparation.h).
  std::vector<ShearSpring> ShearSprings() const;
  // Gives every listed pair found in `springs` its spring (brings the list up to date first).
  void RestoreShearSprings(const std::vector<ShearSpring>& springs);

  // Multiplies every radius by `factor` (mass follows); the rebuild test accounts for the growth.
  void ScaleRadii(double factor);
  // Forces a contact-list rebuild before the next step.
  void RequestRebuild() { rebuild_requested_ = true; }
  // Brings the contact list up to date now, as Step() does first: for measurements of the
  // contacts before the first step.
  void RefreshContactList() {
    if (NeedsRebuild()) Rebuild();
  }

  void set_contact_model(const ContactModel& model);
  const ContactModel& contact_model() const { return model_; }
  const EngineOptions& options() const { return options_; }
  void set_local_damping(double alpha);

  // Changes through this reference must be made before the next Step(): calling it marks the
  // force pass's copy of the particles' state (their packed rows) stale, so the next step packs
  // them afresh; a change made later, through a reference kept across steps, would go unseen.
  Particles& particles() {
    packed_current_ = false;
    return particles_;
  }
  const Particles& particles() const { return particles_; }
  // Fixes each thread's share of the particles (one positive number per thread, any sum) from
  // the next rebuild on, instead of the measured balance: for tests that results do not depend
  // on the split, and for measurements. It does not hasten that rebuild (the rebuilds' timing
  // is part of the results: each reorders the particles).
  void SetThreadShares(const std::vector<double>& shares);
  // Each thread's particles since the last rebuild (empty before the first).
  const ParticleRanges& particle_ranges() const { return ranges_; }
  // For tests: whether the force pass's packed rows are marked current, and whether they are.
  bool packed_rows_marked_current() const { return packed_current_; }
  bool PackedRowsMatchParticles() const;
  const ContactList& contacts() const { return contacts_; }
  std::vector<PlaneWall>& planes() { return walls_.planes; }
  const std::vector<PlaneWall>& planes() const { return walls_.planes; }
  std::vector<CylinderWall>& cylinders() { return walls_.cylinders; }
  const std::vector<CylinderWall>& cylinders() const { return walls_.cylinders; }
  // Every wall under one numbering (planes first), for loops over walls of either kind.
  const WallSet& walls() const { return walls_; }
  // Index of the particle with a stable id, or -1.
  std::int32_t IndexOfId(std::int32_t id) const;

  const BondBreaks& bond_breaks() const { return bond_breaks_; }
  const StepTiming& timing() const { return timing_; }
  void ResetTiming() { timing_ = StepTiming(); }
  long step_count() const { return step_count_; }
  double time() const { return time_; }
  int threads() const { return threads_; }

  // Shear history of particle i against wall w (walls numbered planes first, then cylinders).
  const ContactHistory& wall_history(int wall, std::size_t i) const {
    return wall_history_[wall][i];
  }

 private:
  static constexpr int kMaxWalls = 8;  // wall membership is a bit mask in one byte
  // A wall contact that carries force in this step. Each thread lists those it meets, in
  // particle order, one list per wall: what the wall tallies add. Each thread's lists lie on
  // cache lines of their own, as the threads append at once. A list is sized at the start of
  // the step to the wall's candidates (an upper bound), so appending never reallocates: the
  // possible reallocation call made the compiler spill each force to the stack in pieces and
  // reload it whole, a failed store forward that cost a third of the wall contacts' time.
  struct WallContactForce {
    Vec3 force;            // on the particle, N
    double normal_spring;  // normal force, N
    // dFn / d(overlap), N/m: kn for the linear law, 3/2 of the secant for Hertz-Mindlin, whose
    // stiffness grows with the overlap. The servo divides the stress error by their sum.
    double normal_stiffness;
  };
  struct alignas(64) ThreadWallContacts {
    std::vector<WallContactForce> of_wall[kMaxWalls];
    std::size_t count[kMaxWalls] = {};  // entries of of_wall[w] filled in this step
  };

  int wall_count() const { return walls_.count(); }
  bool NeedsRebuild() const;
  void Rebuild();
  // The force pass with viscous dashpots (LinearContact per pair), then the particle update:
  // two parallel regions.
  void ComputePairForces();
  void IntegrateParticles();
  // Without dashpots: the vectorized force pass and the particle update in one parallel region;
  // stores the time the forces were done (omp_get_wtime) in forces_done.
  void ForcesAndMotion(double* forces_done);
  // The particle update's parts: set-up, one thread's share (thread of team; its wall contacts
  // added to `tallies` in thread order; its head last, after the previous thread's force pass
  // of step `wait_for`, -1 for none; its working time, waits left out, in *working if given;
  // returns its largest squared displacement, m^2), one range of it, and the end.
  struct MotionPass;
  MotionPass PrepareMotionPass();
  double MoveShare(MotionPass pass, int thread, int team, WallTally* tallies, long wait_for,
                   double* working);
  double MoveRange(const MotionPass& pass, long begin, long end, ThreadWallContacts* found);
  // The pair block where thread `thread` of `team` starts in the force pass (thread == team: the
  // end): that of the first pair of the first particle it moves.
  long PairSplit(int thread, int team) const;
  void FinishMotionPass(const WallTally* tallies, double max_d2);
  // Force and torque of particle i's wall contacts (pass 2, wall candidates only); those that
  // carry force are appended to `found`'s lists.
  struct WallLoad {
    Vec3 force, torque;
  };
  WallLoad WallContacts(long i, int walls, double dt, ThreadWallContacts* found);
  // Adds the contacts a thread found to each wall's tally (after pass 2).
  void AddToWallTallies(const ThreadWallContacts& found, WallTally* tallies) const;
  void MoveWalls();
  const LinearContactParams& WallParams(int wall) const { return walls_.contact(wall); }

  EngineOptions options_;
  ContactModel model_;
  int threads_ = 1;
  Particles particles_;
  ContactList contacts_;
  ContactListScratch contact_scratch_;
  // Buffers the rebuild's reordering fills and swaps in (their contents mean nothing).
  Particles permute_scratch_;
  std::vector<std::vector<ContactHistory>> history_scratch_;  // one per wall
  // The force pass's rows; current (equal to particles_) after each step's particle update, until
  // anything else changes the particles (reordering, radii, the mutable accessor).
  std::vector<PackedParticle> packed_particles_;
  CellGrid grid_;
  WallSet walls_;

  // Per wall, per particle: contact history.
  std::vector<std::vector<ContactHistory>> wall_history_;
  // The walls within reach of each particle since the last rebuild, as bits.
  std::vector<std::uint8_t> wall_mask_;
  // Per wall: the particles whose mask holds it (an upper bound on its contacts in a step).
  std::size_t wall_candidates_[kMaxWalls] = {};
  // Two per thread: its range's head's, then the rest's (MoveShare).
  std::vector<ThreadWallContacts> wall_contacts_;
  // Per thread: the end of its range's head (FindRangeHeads), and when its force pass was last
  // done (the step count; on a line of its own).
  std::vector<long> head_end_;
  bool heads_fit_ = false;
  struct alignas(64) PassDone {
    std::atomic<long> step{-1};
  };
  std::unique_ptr<PassDone[]> pass1_done_;  // threads_ of them
  void FindRangeHeads();

  // Load balance. Each thread's particles (ParticleRanges), set at each rebuild in proportion
  // to the threads' shares; the shares follow the threads' measured speeds (BalanceThreads),
  // as the cores of a shared host do not run equally fast (on the 2-core machine one thread
  // was at times ~15 % slower than the other through a whole run, either one). Which thread
  // computes what changes no result.
  ParticleRanges ranges_;
  std::vector<double> thread_shares_;
  bool shares_fixed_ = false;      // SetThreadShares: no balancing
  struct alignas(64) ThreadBusy {  // on a line of its own: each thread adds to it every step
    double seconds = 0.0;          // in the two passes (not waiting) since the last rebuild
  };
  std::vector<ThreadBusy> thread_busy_;
  void BalanceThreads();

  // Rebuild bookkeeping: positions, wall positions and radius growth at the last rebuild.
  std::vector<Vec3> position_ref_;
  std::vector<double> wall_ref_;
  double max_displacement_ = 0.0;  // since the last rebuild, m
  double radius_growth_ = 0.0;     // largest radius increase since the last rebuild, m
  bool rebuild_requested_ = true;
  bool list_valid_ = false;
  bool packed_current_ = false;  // packed_particles_ hold particles_'s state
  // The kernel loops' implementation (simd_path.h), as the process decided it: every engine of a
  // process takes the same one.
  SimdPath simd_path_ = FastestSimdPath();

  double time_step_ = 0.0;
  double time_ = 0.0;
  long step_count_ = 0;
  BondBreaks bond_breaks_;
  // Bonds still intact; while 0 the force pass skips the bond arithmetic.
  long bonds_remaining_ = 0;
  StepTiming timing_;
};

}  // namespace triaxcal::kernel
