// The particle-particle force pass for the common case, written for SIMD: no viscous dashpots
// (PFC's default), with or without contact bonds. The arithmetic is the linear law and the
// contact bond of linear_contact.h with every branch turned into a select, so that the compiler
// evaluates 8 (AVX-512) or 4 (AVX2) pairs at once; tests/kernel/pair_kernel_test.cpp checks it
// against LinearContact.
//
// Thread-count independence: pairs are processed in blocks of kPairBlock with no scalar
// remainder (the list is padded to a whole block), so every pair goes through the same
// instructions whatever the schedule.
#pragma once

#include <cstdint>
#include <vector>

#include "kernel/contact/linear_contact.h"
#include "kernel/neighbor/contact_list.h"
#include "kernel/state/particles.h"

namespace triaxcal::kernel {

constexpr int kPairBlock = static_cast<int>(kPairPadding);

// One particle's state as the pass reads it, in three 32-byte rows: the gather loads a pair's
// particles with six whole-row loads from one 96-byte record (instead of 28 scalar loads from
// four arrays) and transposes them in registers. Copied from Particles at the start of every
// pass (about 4 % of the step), so nothing else has to keep a second copy of the state in step.
struct alignas(32) PackedParticle {
  double x, y, z, radius;       // m
  double vx, vy, vz, unused_v;  // m/s
  double wx, wy, wz, unused_w;  // rad/s
};

// Computes every listed pair's force and torques into its contribution slots and updates the
// pairs' history (shear spring, bond, activity). Requires zero damping ratios; `any_bonded`
// false promises that no listed pair is bonded. `packed` is the caller's scratch buffer, kept
// between steps so that the step allocates nothing. Returns the bonds that broke in this step.
BondBreaks ComputeUndampedPairForces(const Particles& particles, const LinearContactParams& params,
                                     const BondStrength& bond, double dt, int threads,
                                     bool any_bonded, ContactList* list,
                                     std::vector<PackedParticle>* packed);

}  // namespace triaxcal::kernel
