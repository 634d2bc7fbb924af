// The Verlet list of particle pairs that may touch before the next rebuild: every pair (i, j),
// i < j, whose surfaces are closer than `skin`, plus every bonded pair however far apart. Each
// pair carries its contact history, which is handed over from the previous list at every rebuild
// (also after particles were reordered), so shear springs and bonds never notice a rebuild.
//
// For thread-count-independent force sums, forces are not accumulated concurrently: pass 1
// writes each pair's contribution to each of its two particles into a slot reserved for it
// (`contribution`, grouped by particle: first the pairs where the particle is first, then those
// where it is second), pass 2 lets each particle sum its own slots in order.
#pragma once

#include <cstdint>
#include <vector>

#include "kernel/contact/linear_contact.h"
#include "kernel/neighbor/cell_grid.h"
#include "kernel/state/particles.h"

namespace triaxcal::kernel {

// Pair data is stored as one array per component so that the force pass reads and writes
// consecutive pairs with whole vector loads and stores (kernel/contact/undamped_pair_kernel.cpp).
constexpr std::size_t kPairPadding = 8;

// What one pair gives one of its particles: force on it, N, and torque on it, N m. One record per
// slot, so the force pass writes, and the particle's sum reads, one contiguous 48-byte record
// instead of six scattered doubles.
struct Contribution {
  double fx, fy, fz, tx, ty, tz;
};

struct ContactList {
  std::vector<std::int32_t> first, second;  // sorted by (first, second), first < second

  // History: shear force on the first particle, N; bond and activity flags.
  std::vector<double> shear_x, shear_y, shear_z;
  std::vector<std::uint8_t> bonded, active;

  // Where pair k's contributions go: slot_first[k] for its first particle, slot_second[k] for
  // its second (padding pairs write to the spare slot at the end).
  std::vector<std::int32_t> slot_first, slot_second;
  // Particle i's slots are [contribution_begin[i], contribution_begin[i + 1]).
  std::vector<std::int32_t> contribution_begin;
  // The last step's contributions.
  std::vector<Contribution> contribution;

  // Pairs whose first particle is i: [own_begin[i], own_begin[i + 1]).
  std::vector<std::int32_t> own_begin;
  // Pairs whose second particle is i: incoming_pair[incoming_begin[i] .. incoming_begin[i + 1]).
  std::vector<std::int32_t> incoming_begin, incoming_pair;

  // Number of listed pairs. The arrays are longer: padded with copies of a harmless pair to a
  // whole number of kPairPadding, so the SIMD force pass needs no scalar remainder loop.
  std::size_t size() const { return pair_count; }
  std::size_t pair_count = 0;

  ContactHistory history(std::size_t k) const {
    ContactHistory h;
    h.shear_force = Vec3(shear_x[k], shear_y[k], shear_z[k]);
    h.bonded = bonded[k];
    h.active = active[k];
    return h;
  }
  void set_history(std::size_t k, const ContactHistory& h) {
    shear_x[k] = h.shear_force.x;
    shear_y[k] = h.shear_force.y;
    shear_z[k] = h.shear_force.z;
    bonded[k] = h.bonded;
    active[k] = h.active;
  }
  // Force of pair k on its first particle in the last step, N.
  Vec3 force(std::size_t k) const {
    const std::int32_t s = slot_first[k];
    return {contribution[s].fx, contribution[s].fy, contribution[s].fz};
  }
  // Records pair k's force on its first particle (the second gets -force) and both torques.
  void set_force(std::size_t k, const Vec3& f, const Vec3& t_first, const Vec3& t_second) {
    SetContribution(slot_first[k], f, t_first);
    SetContribution(slot_second[k], -f, t_second);
  }
  void SetContribution(std::int32_t s, const Vec3& f, const Vec3& t) {
    contribution[s] = {f.x, f.y, f.z, t.x, t.y, t.z};
  }
  // Sizes every per-pair array to `pairs` (new forces are written by the next force pass).
  void Resize(std::size_t pairs);
  // Lays out the contribution slots from first/second (after they are final).
  void AssignSlots(std::size_t particles);
};

// Rebuilds `list` for the particles as they are now. `new_index_of_old` maps the particle indices
// the old list was built with to the current ones (the identity when nothing was reordered; empty
// means the identity). `grid` must have been built on the current particles with cells at least
// 2 r_max + skin wide. Runs on `threads` OpenMP threads; the result does not depend on it.
void RebuildContactList(const Particles& particles, const CellGrid& grid, double skin,
                        const std::vector<std::int32_t>& new_index_of_old, int threads,
                        ContactList* list);

// The same pairs found by brute force over all N^2 / 2 pairs (for tests).
std::vector<std::pair<std::int32_t, std::int32_t>> BruteForcePairs(const Particles& particles,
                                                                   double skin);

}  // namespace triaxcal::kernel
