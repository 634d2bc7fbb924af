// The Verlet list of particle pairs that may touch before the next rebuild: every pair (i, j),
// i < j, whose surfaces are closer than `skin`, plus every bonded pair however far apart. Each
// pair carries its contact history, which is handed over from the previous list at every rebuild
// (also after particles were reordered), so shear springs and bonds never notice a rebuild.
//
// For thread-count-independent force sums, forces are not scattered: pass 1 writes each pair's
// force into `force`, pass 2 lets each particle sum its own pairs ("own" pairs where it is
// first, then "incoming" pairs where it is second), always in the same order.
#pragma once

#include <cstdint>
#include <vector>

#include "kernel/contact/linear_contact.h"
#include "kernel/neighbor/cell_grid.h"
#include "kernel/state/particles.h"

namespace triaxcal::kernel {

// A pair's contribution in the last step.
struct PairForce {
  Vec3 force;           // on the first particle, N (the second gets -force)
  Vec3 torque_first;    // on the first particle, N m
  Vec3 torque_second;   // on the second particle, N m
};

struct ContactList {
  std::vector<std::int32_t> first, second;  // sorted by (first, second), first < second
  std::vector<ContactHistory> history;
  std::vector<PairForce> force;
  // Pairs whose first particle is i: [own_begin[i], own_begin[i + 1]).
  std::vector<std::int32_t> own_begin;
  // Pairs whose second particle is i: incoming_pair[incoming_begin[i] .. incoming_begin[i + 1]).
  std::vector<std::int32_t> incoming_begin, incoming_pair;

  std::size_t size() const { return first.size(); }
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
