// The Verlet list of particle pairs that may touch before the next rebuild: every pair (i, j),
// i < j, whose surfaces are closer than `skin`, plus every bonded pair however far apart. Each
// pair carries its contact history, which is handed over from the previous list at every rebuild
// (also after particles were reordered), so shear springs and bonds never notice a rebuild.
//
// For thread-count-independent force sums, forces are not accumulated concurrently: pass 1
// writes each pair's contributions to its two particles into records of their own, pass 2 lets
// each particle sum its records in a fixed order: the pairs where it is first, then those where
// it is second, each in list order. The records lie in exactly that order, one contiguous run per
// particle, so a particle's sum is one loop over consecutive records: the force pass's stores go
// where the sum's loads want them, instead of the sum chasing pair indices through two loops.
#pragma once

#include <cstdint>
#include <vector>

#include "kernel/contact/contact_history.h"
#include "kernel/core/simd_path.h"
#include "kernel/neighbor/cell_grid.h"
#include "kernel/state/particle_split.h"
#include "kernel/state/particles.h"

namespace triaxcal::kernel {

// Pair data is stored as one array per component so that the force pass reads and writes
// consecutive pairs with whole vector loads and stores (kernel/contact/undamped_pair_kernel.cpp).
// The force pass works on blocks of this many pairs. A block's law runs as three loops
// (undamped_pair_kernel.cpp), each of eight AVX-512 iterations (sixteen AVX2) whose square-root
// and division chains the core can overlap. Measured per step on a Zen 5 machine, 1 thread,
// binaries alternated: 64 ~1.5 % faster than 32, 128 no faster than 64, 16 ~5 % slower than 32
// (earlier, with the law as one loop, 32 was ~12 % faster than 8). Results do not depend on it:
// each pair's arithmetic is the same whatever the block.
constexpr std::size_t kPairPadding = 64;

// Records that different threads write in the force pass are kept this many records apart in a
// run (zero records between them: two of 48 bytes, more than a 64-byte cache line), so that no
// cache line is written by two cores: a line that two cores write in turn crosses between
// their caches each time (~100-350 ns a round trip on the 2-core machine, as loaded). Each
// thread writes the records of the pairs whose first particle it moves (the rebuild's shares;
// Engine::PairSplit rounds that split to whole blocks of pairs, so up to half a block of pairs
// at a border go to the neighbour). Only the runs of particles with pairs in an earlier share,
// and the first run of each share, have gaps; the sums add the zeros.
constexpr std::int32_t kRecordSeparation = 2;

// What one pair gives one of its particles: force on it, N, and torque on it, N m, as one
// contiguous 48-byte record that the force pass writes and the particle's sum reads whole.
struct Contribution {
  double fx, fy, fz, tx, ty, tz;
};

struct ContactList {
  std::vector<std::int32_t> first, second;  // sorted by (first, second), first < second

  // History: shear force on the first particle, N; rolling moment on it, N m (0 without rolling
  // friction); bond and activity flags.
  std::vector<double> shear_x, shear_y, shear_z;
  std::vector<double> rolling_x, rolling_y, rolling_z;
  std::vector<std::uint8_t> bonded, active;

  // The last step's contributions: pair k's to its first particle in contribution[own_slot[k]],
  // to its second in contribution[incoming_slot[k]]. Particle i's records are
  // [run_begin[i], run_begin[i + 1]): its own pairs', then its incoming pairs', each in list
  // order, with gaps of zero records where the thread that writes them changes
  // (kRecordSeparation); no pair writes a gap. Padding pairs (see below) write to slots of their
  // own after the last run.
  std::vector<Contribution> contribution;
  std::vector<std::int32_t> own_slot, incoming_slot, run_begin;
  // Particle i's pairs as first particle are [own_begin[i], own_begin[i + 1]) (one per particle
  // and one more): where the next rebuild finds the histories to hand over.
  std::vector<std::int32_t> own_begin;
  // Number of listed pairs. The arrays are longer: padded with copies of a harmless pair to a
  // whole number of kPairPadding, so the SIMD force pass needs no scalar remainder loop.
  std::size_t size() const { return pair_count; }
  std::size_t pair_count = 0;

  ContactHistory history(std::size_t k) const {
    ContactHistory h;
    h.shear_force = Vec3(shear_x[k], shear_y[k], shear_z[k]);
    h.rolling_moment = Vec3(rolling_x[k], rolling_y[k], rolling_z[k]);
    h.bonded = bonded[k];
    h.active = active[k];
    return h;
  }
  void set_history(std::size_t k, const ContactHistory& h) {
    shear_x[k] = h.shear_force.x;
    shear_y[k] = h.shear_force.y;
    shear_z[k] = h.shear_force.z;
    rolling_x[k] = h.rolling_moment.x;
    rolling_y[k] = h.rolling_moment.y;
    rolling_z[k] = h.rolling_moment.z;
    bonded[k] = h.bonded;
    active[k] = h.active;
  }
  // Force of pair k on its first particle in the last step, N.
  Vec3 force(std::size_t k) const {
    const Contribution& c = contribution[own_slot[k]];
    return {c.fx, c.fy, c.fz};
  }
  // Records pair k's force on its first particle (the second gets -force) and both torques.
  void set_force(std::size_t k, const Vec3& f, const Vec3& t_first, const Vec3& t_second) {
    contribution[own_slot[k]] = {f.x, f.y, f.z, t_first.x, t_first.y, t_first.z};
    contribution[incoming_slot[k]] = {-f.x, -f.y, -f.z, t_second.x, t_second.y, t_second.z};
  }
  // Sizes every per-pair array to `pairs` (the real pairs' slots and new forces are written by
  // RebuildContactList and the next force pass).
  void Resize(std::size_t pairs);
  // Sizes the records for runs of `run_records` in all and gives the padding pairs their slots,
  // after the runs.
  void PlaceRecords(std::size_t run_records);
};

// What a rebuild keeps from one call to the next, so that in steady state it allocates nothing:
// the reordering's inverse, the old pairs whose particles swapped order, and each thread's share
// of the new pairs. Owned by whoever rebuilds (the engine); its contents mean nothing between
// calls.
struct ContactListScratch {
  struct Candidate {
    std::int32_t j;
    ContactHistory history;
  };
  // An old pair worth keeping whose first particle now comes after its second: new indices of
  // its particles (lower, upper) and its index in the old list.
  struct SwappedPair {
    std::int32_t lower, upper, old_pair;
  };
  // One thread's share: the pairs of a contiguous range of particles, in list order, and per
  // particle the number of its incoming pairs in this share (then, while slots are assigned, the
  // next free incoming slot's offset). Aligned to its own cache lines: the threads grow their
  // vectors at once, and vector headers side by side made every push_back a shared-line write.
  struct alignas(64) ThreadShare {
    std::vector<std::int32_t> first, second;
    std::vector<ContactHistory> history;
    std::vector<Candidate> candidates;  // for merging bonded pairs beyond the skin into order
    std::vector<SwappedPair> swapped;   // found among this share's particles' old pairs
    std::vector<std::int32_t> incoming;
    std::size_t offset = 0;    // where the share starts in the list
    std::int32_t records = 0;  // contribution records of its particles
  };
  std::vector<ThreadShare> shares;
  // The old index of the particle now at i (when the rebuild reordered them).
  std::vector<std::int32_t> old_of_new;
  // Every share's swapped pairs, ordered by (lower, upper).
  std::vector<SwappedPair> swapped;
  std::vector<std::int32_t> own_count;   // per particle
  std::vector<std::int32_t> own_offset;  // per particle: its own records' place in its run
  std::vector<std::uint8_t> separated;   // per particle: its run has gaps (zeroed at each rebuild)
  // The particles' positions, one array per component, and radii, for the vector candidate scan.
  std::vector<double> x, y, z, r;
};

// Rebuilds `list` for the particles as they are now. `new_index_of_old` maps the particle indices
// the old list was built with to the current ones (the identity when nothing was reordered; empty
// means the identity). `grid` must have been built on the current particles with cells at least
// 2 r_max + skin wide. Runs on `threads` OpenMP threads; the result does not depend on it.
// `path` picks the candidate scan's implementation; both find the same pairs (the same
// arithmetic in the same order, four candidates to a register on the AVX path).
// `ranges`: each thread's particles (ParticleRanges; empty: equal ranges), those whose records
// it will sum in the particle update.
void RebuildContactList(const Particles& particles, const CellGrid& grid, double skin,
                        const std::vector<std::int32_t>& new_index_of_old, int threads,
                        ContactList* list, ContactListScratch* scratch,
                        SimdPath path = FastestSimdPath(), const ParticleRanges& ranges = {});
// The same with scratch of its own (for tests and one-off lists).
void RebuildContactList(const Particles& particles, const CellGrid& grid, double skin,
                        const std::vector<std::int32_t>& new_index_of_old, int threads,
                        ContactList* list);

// The same pairs found by brute force over all N^2 / 2 pairs (for tests).
std::vector<std::pair<std::int32_t, std::int32_t>> BruteForcePairs(const Particles& particles,
                                                                   double skin);

}  // namespace triaxcal::kernel
