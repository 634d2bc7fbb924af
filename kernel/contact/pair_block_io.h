// Moving data in and out of the SIMD pair pass (undamped_pair_kernel.cpp): the particles' state
// packed into rows, a block of pairs gathered into lanes, and the block's forces written to the
// pairs' contribution records. Each has a portable version and an AVX one that moves the
// same values with whole-row loads, in-register transposes and vector stores; they give the
// same bits (tests/kernel/contact_paths_test.cpp).
#pragma once

#include <cstdint>

#include "kernel/core/simd_path.h"
#include "kernel/neighbor/contact_list.h"
#include "kernel/state/packed_particle.h"
#include "kernel/state/particles.h"

namespace triaxcal::kernel {

// Pairs per block: the list is padded to a whole number of blocks, so every pair goes through
// the same instructions whatever the schedule.
constexpr int kPairBlock = static_cast<int>(kPairPadding);

// One block's particle data, gathered into lanes so the arithmetic runs on whole vectors.
struct alignas(64) BlockInput {
  double dx[kPairBlock], dy[kPairBlock], dz[kPairBlock];     // x_j - x_i, m
  double ri[kPairBlock], rj[kPairBlock];                     // radii, m
  double dvx[kPairBlock], dvy[kPairBlock], dvz[kPairBlock];  // v_j - v_i, m/s
  double wix[kPairBlock], wiy[kPairBlock], wiz[kPairBlock];  // omega_i, rad/s
  double wjx[kPairBlock], wjy[kPairBlock], wjz[kPairBlock];  // omega_j, rad/s
  double bonded[kPairBlock];                                 // 1 if a bond joins them
};

struct alignas(64) BlockOutput {
  double active[kPairBlock], bonded[kPairBlock];  // the flags after this step, 0 or 1
  double event[kPairBlock];  // 0 none, 1 bond broke in tension, 2 bond broke in shear
  double fx[kPairBlock], fy[kPairBlock], fz[kPairBlock];     // on the first particle, N
  double t1x[kPairBlock], t1y[kPairBlock], t1z[kPairBlock];  // torque on the first, N m
  double t2x[kPairBlock], t2y[kPairBlock], t2z[kPairBlock];  // torque on the second, N m
};

// Copies particles [begin, end) into `packed` (sized for all of them).
void PackParticles(const Particles& particles, long begin, long end, PackedParticle* packed,
                   SimdPath path);

// Fills `in` (all but the bond flags) for the block's pairs (first[l], second[l]).
void GatherBlock(const PackedParticle* packed, const std::int32_t* first,
                 const std::int32_t* second, BlockInput* in, SimdPath path);

// Writes the block's contributions to its pairs' records (ContactList): (f, t1) for each pair's
// first particle to records[own_slot[l]], (-f, t2) for its second to records[incoming_slot[l]]
// (the slot pointers point at the block's first pair).
void ScatterBlock(const BlockOutput& out, Contribution* records, const std::int32_t* own_slot,
                  const std::int32_t* incoming_slot, SimdPath path);

}  // namespace triaxcal::kernel
