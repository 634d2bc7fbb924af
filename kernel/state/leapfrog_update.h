// The particle update of one step (central differences with PFC's local damping), four particles
// at a time: the hot half of Engine::IntegrateParticles once the forces are summed.
//
// Thread-count independence: particles are moved in blocks of kMoveBlock numbered from the start
// of the arrays, and a block takes the vector path exactly when it is whole, so every particle
// goes through the same instructions whatever the number of threads. The portable path (the
// array's last, partial block, and every block without the AVX path) computes the same values
// bit for bit: the same operations in the same order, fused multiply-adds where the vector path
// fuses (tests/kernel/leapfrog_update_test.cpp).
#pragma once

#include <cmath>

#include "kernel/core/simd_path.h"
#include "kernel/core/vec3.h"
#include "kernel/state/packed_particle.h"
#include "kernel/state/particle_split.h"
#include "kernel/state/particles.h"

namespace triaxcal::kernel {

struct MotionParams {
  double dt = 0.0;             // s
  double local_damping = 0.0;  // alpha, [0, 1)
  Vec3 gravity;                // m/s^2
};

// Raw views of the arrays the update reads and writes.
struct MotionArrays {
  Vec3* __restrict force;  // in: contact and wall forces; out: plus gravity, N
  const Vec3* __restrict torque;
  Vec3* __restrict velocity;
  Vec3* __restrict angular_velocity;
  Vec3* __restrict position;
  const Vec3* __restrict reference;  // positions at the last rebuild
  const double* __restrict inv_mass;
  const double* __restrict inv_inertia;
  const double* __restrict radius;
  // out, if not null: the moved particles' rows for the next pair pass (position, radius,
  // velocity, angular velocity), written from the values just computed.
  PackedParticle* __restrict rows = nullptr;
};

// Local damping (PFC): each component of the force is reduced by alpha |F| against the motion
// (not at all for a component at rest). A select, not a branch: the sign of v is random.
inline double LocallyDamped(double f, double v, double alpha) {
  const double reduction = std::copysign(alpha * std::fabs(f), v);
  return f - (v != 0.0 ? reduction : 0.0);
}

// Moves particles [first, first + count), count <= kMoveBlock, one step: adds gravity to the
// force, updates velocities (local damping), angular velocities and positions, and writes their
// rows if `a.rows` is set. Returns the largest squared displacement from the reference among
// them, m^2.
double MoveParticleBlock(const MotionArrays& a, const MotionParams& m, long first, long count,
                         SimdPath path = FastestSimdPath());

}  // namespace triaxcal::kernel
