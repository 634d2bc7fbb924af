// The particle-particle force pass for the common case, written for SIMD: no bonded contact in
// the list and no viscous dashpots. The arithmetic is the linear law of linear_contact.h with
// every branch turned into a select, so that the compiler can evaluate 8 (AVX-512) or 4 (AVX2)
// pairs at once; tests/kernel/pair_kernel_test.cpp checks it against LinearContact.
//
// Thread-count independence: pairs are processed in blocks of kPairBlock with no scalar
// remainder (the list is padded to a whole block), so every pair goes through the same
// instructions whatever the schedule.
#pragma once

#include <cstdint>

#include "kernel/contact/linear_contact.h"
#include "kernel/neighbor/contact_list.h"
#include "kernel/state/particles.h"

namespace triaxcal::kernel {

constexpr int kPairBlock = static_cast<int>(kPairPadding);

// Computes every listed pair's force and torques into list->force and updates the shear
// history. Requires no bonded pair in the list and zero damping ratios.
void ComputeUnbondedPairForces(const Particles& particles, const LinearContactParams& params,
                               double dt, int threads, ContactList* list);

}  // namespace triaxcal::kernel
