// The Verlet list of particle pairs that may touch before the next rebuild: every pair (i, j),
// i < j, whose surfaces are closer than `skin`, plus every bonded pair however far apart. Each
// pair carries its contact history, which is handed over from the previous list at every rebuild
// (also after particles were reordered), so shear springs and bonds never notice a rebuild.
//
// For thread-count-independent force sums, forces are not accumulated concurrently: pass 1
// writes each pair's contributions to its two particles into the pair's own record
// (`contribution`, in pair order, so the writes stream), pass 2 lets each particle sum its
// records in a fixed order: the pairs where it is first, then those where it is second, each in
// list order.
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

// What one pair gives one of its particles: force on it, N, and torque on it, N m, as one
// contiguous 48-byte record that the force pass writes and the particle's sum reads whole.
struct Contribution {
  double fx, fy, fz, tx, ty, tz;
};

// What pair k gave its first and its second particle in the last step (second.f = -first.f).
struct PairContribution {
  Contribution first, second;
};

struct ContactList {
  std::vector<std::int32_t> first, second;  // sorted by (first, second), first < second

  // History: shear force on the first particle, N; bond and activity flags.
  std::vector<double> shear_x, shear_y, shear_z;
  std::vector<std::uint8_t> bonded, active;

  // The last step's contributions, one record per pair (padding pairs included).
  std::vector<PairContribution> contribution;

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
    const Contribution& c = contribution[k].first;
    return {c.fx, c.fy, c.fz};
  }
  // Records pair k's force on its first particle (the second gets -force) and both torques.
  void set_force(std::size_t k, const Vec3& f, const Vec3& t_first, const Vec3& t_second) {
    contribution[k].first = {f.x, f.y, f.z, t_first.x, t_first.y, t_first.z};
    contribution[k].second = {-f.x, -f.y, -f.z, t_second.x, t_second.y, t_second.z};
  }
  // Sizes every per-pair array to `pairs` (new forces are written by the next force pass).
  void Resize(std::size_t pairs);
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
