// The particle-particle force pass for the common case, written for SIMD: no viscous dashpots
// (PFC's default), with or without contact bonds, with or without rolling resistance. It runs the
// stages of the contact law (contact_law.h: the same branch-free functions the scalar LinearContact
// calls) in loops over blocks of pairs, so that the compiler evaluates 8 (AVX-512) or 4 (AVX2)
// pairs at once (2 with SSE2). Compiled twice: for the build's own target and for AVX2 and FMA
// (simd_path.h), which `path` picks. tests/kernel/contact_paths_test.cpp checks that both give
// LinearContact's bits.
//
// Thread-count independence: pairs are processed in blocks of kPairBlock with no scalar
// remainder (the list is padded to a whole block), so every pair goes through the same
// instructions whatever the schedule.
#pragma once

#include <cstdint>
#include <vector>

#include "kernel/contact/linear_contact.h"
#include "kernel/contact/pair_block_io.h"
#include "kernel/core/simd_path.h"
#include "kernel/neighbor/contact_list.h"
#include "kernel/state/particles.h"

namespace triaxcal::kernel {

// Computes every listed pair's force and torques into its contribution record and updates the
// pairs' history (shear spring, rolling spring where the law has rolling friction, bond,
// activity). Requires zero damping ratios; `any_bonded`
// false promises that no listed pair is bonded. `packed` holds the particles' rows, kept between
// steps so that the step allocates nothing: packed from `particles` first unless `rows_current`
// promises that they already hold the particles' present state (the engine's particle update
// writes them). `path` picks the loops' instruction set and the pack, gather and scatter (all
// give the same bits; the portable ones are there for tests and CPUs without AVX2). Returns the
// bonds that broke in this step.
BondBreaks ComputeUndampedPairForces(const Particles& particles, const LinearContactParams& params,
                                     const BondStrength& bond, double dt, int threads,
                                     bool any_bonded, ContactList* list,
                                     std::vector<PackedParticle>* packed, bool rows_current = false,
                                     SimdPath path = FastestSimdPath());

// The number of pair blocks of kPairBlock pairs the pass works on (the list is padded to whole
// blocks).
long PairBlocks(const ContactList& list);

// Thread `thread`'s share of the same pass, for a caller that runs it inside a parallel region
// of its own (`team` threads, every one of which calls this once): the pairs of blocks
// [first_block, end_block); the shares must cover [0, PairBlocks) once. `packed` must hold a row
// per particle; unless `rows_current`, the team packs them first (each thread n / team of them,
// then a barrier). Returns the bonds that broke in this share. Ends without a barrier: the
// caller needs one before any thread reads the contribution records.
BondBreaks UndampedPairForcesShare(const Particles& particles, const LinearContactParams& params,
                                   const BondStrength& bond, double dt, bool any_bonded,
                                   ContactList* list, PackedParticle* packed, bool rows_current,
                                   int thread, int team, long first_block, long end_block,
                                   SimdPath path = FastestSimdPath());

}  // namespace triaxcal::kernel
