// One particle's state in the layout the SIMD pair pass reads (kernel/contact/pair_block_io.h):
// three 32-byte rows, so a pair's two particles come in with six whole-row loads from one record
// each (instead of 28 scalar loads from four arrays) and are transposed in registers. The rows
// are a copy of Particles: the particle update writes them for the particles it moves, while
// their values are still in registers, and the pass packs them afresh from Particles after
// anything else changed the particles (Engine).
#pragma once

namespace triaxcal::kernel {

struct alignas(32) PackedParticle {
  double x, y, z, radius;       // m
  double vx, vy, vz, unused_v;  // m/s; the unused lanes are 0
  double wx, wy, wz, unused_w;  // rad/s
};

}  // namespace triaxcal::kernel
