#include "kernel/contact/undamped_pair_kernel.h"

#include <omp.h>

#include <cmath>

namespace triaxcal::kernel {
namespace {

// What one loop of a block's law passes to the next (see the loops).
struct alignas(64) BlockMiddle {
  double dist[kPairBlock], inv[kPairBlock];               // |x_j - x_i|, m, and 1 / it
  double nx[kPairBlock], ny[kPairBlock], nz[kPairBlock];  // unit normal, i to j
  double sx[kPairBlock], sy[kPairBlock], sz[kPairBlock];  // shear spring before the limits, N
};

// kBonds = false when no pair is bonded: the bond arithmetic folds away (about 10 % of a step).
// The pointers are this thread's own locals, which no store can alias.
template <bool kBonds>
BondBreaks UndampedPairForcesShare(const Particles& particles, const LinearContactParams& params,
                                   const BondStrength& bond, double dt, ContactList* list,
                                   PackedParticle* __restrict packed, bool rows_current,
                                   SimdPath path, int thread, int team, long first_block,
                                   long end_block) {
  const long n = static_cast<long>(particles.size());
  const std::int32_t* __restrict first = list->first.data();
  const std::int32_t* __restrict second = list->second.data();
  double* __restrict shear_x = list->shear_x.data();
  double* __restrict shear_y = list->shear_y.data();
  double* __restrict shear_z = list->shear_z.data();
  std::uint8_t* __restrict active = list->active.data();
  std::uint8_t* __restrict bonded = list->bonded.data();
  Contribution* __restrict records = list->contribution.data();
  const std::int32_t* __restrict own_slot = list->own_slot.data();
  const std::int32_t* __restrict incoming_slot = list->incoming_slot.data();
  const double kn = params.normal_stiffness, ks_dt = params.shear_stiffness * dt;
  const double mu = params.friction;
  const double tensile = bond.tensile, shear2 = bond.shear * bond.shear;
  long broke_tensile = 0, broke_shear = 0;

  // Unless the rows are current (the last step's particle update wrote them), each thread packs
  // an equal share of the particles; the barrier makes every row visible before any pair reads
  // it.
  if (!rows_current) {
    PackParticles(particles, n * thread / team, n * (thread + 1) / team, packed, path);
#pragma omp barrier
  }
  for (long b = first_block; b < end_block; ++b) {
    const long k0 = b * kPairBlock;
    BlockInput in;
    BlockOutput out;
    GatherBlock(packed, first + k0, second + k0, &in, path);
    if constexpr (kBonds) {
      // The pragma matters: without it GCC 12 merges this loop's branches into the control
      // flow in front of the arithmetic loop below, which then stays scalar ("not vectorized:
      // control flow in loop"), and the bonded pass ran 2.5 times slower.
#pragma omp simd
      for (int l = 0; l < kPairBlock; ++l) in.bonded[l] = bonded[k0 + l] != 0 ? 1.0 : 0.0;
    }
    // The law in three loops, each ending at a square root or a division. As one loop, every
    // lane chained sqrt -> div -> div -> sqrt -> div, the iterations waited on those chains
    // rather than overlapping them: the pass took ~9 % longer (233 vs 213 us a step, 2.42 vs
    // 2.55e7 particle-steps/s on 1 thread, Zen 5; perf put a quarter of the loop on its last
    // sqrt and div).
    // What a later loop needs is passed in `mid` or recomputed from the inputs by the same
    // operations, so every value is what the single loop computed, bit for bit.
    BlockMiddle mid;
#pragma omp simd
    for (int l = 0; l < kPairBlock; ++l) {
      const double dx = in.dx[l], dy = in.dy[l], dz = in.dz[l];
      const double dist = std::sqrt(dx * dx + dy * dy + dz * dz);
      mid.dist[l] = dist;
      mid.inv[l] = 1.0 / dist;
    }
#pragma omp simd
    for (int l = 0; l < kPairBlock; ++l) {
      const long k = k0 + l;
      const double inv = mid.inv[l];
      const double nx = in.dx[l] * inv, ny = in.dy[l] * inv, nz = in.dz[l] * inv;
      const double ri = in.ri[l], rj = in.rj[l];
      const double overlap = (ri + rj) - mid.dist[l];
      const double arm_i = ri - 0.5 * overlap, arm_j = rj - 0.5 * overlap;
      // Relative velocity of j's surface with respect to i's at the contact point.
      const double ax = arm_i * in.wix[l] + arm_j * in.wjx[l];
      const double ay = arm_i * in.wiy[l] + arm_j * in.wjy[l];
      const double az = arm_i * in.wiz[l] + arm_j * in.wjz[l];
      const double vx = in.dvx[l] - (ay * nz - az * ny);
      const double vy = in.dvy[l] - (az * nx - ax * nz);
      const double vz = in.dvz[l] - (ax * ny - ay * nx);
      const double vn = vx * nx + vy * ny + vz * nz;
      // Shear history into the tangent plane, magnitude kept to second order (see
      // LinearContact), then the increment ks vt dt.
      const double sx = shear_x[k], sy = shear_y[k], sz = shear_z[k];
      const double off = sx * nx + sy * ny + sz * nz;
      const double s2 = sx * sx + sy * sy + sz * sz;
      const double keep = s2 > 0.0 ? 1.0 + 0.5 * off * off / s2 : 1.0;
      mid.sx[l] = (sx - off * nx) * keep + ks_dt * (vx - vn * nx);
      mid.sy[l] = (sy - off * ny) * keep + ks_dt * (vy - vn * ny);
      mid.sz[l] = (sz - off * nz) * keep + ks_dt * (vz - vn * nz);
      mid.nx[l] = nx;
      mid.ny[l] = ny;
      mid.nz[l] = nz;
    }
#pragma omp simd
    for (int l = 0; l < kPairBlock; ++l) {
      const long k = k0 + l;
      const double dx = in.dx[l], dy = in.dy[l], dz = in.dz[l];
      const double ri = in.ri[l], rj = in.rj[l];
      const double dist2 = dx * dx + dy * dy + dz * dz;
      const double reach = ri + rj;
      const bool touching = dist2 < reach * reach;
      const double overlap = reach - mid.dist[l];
      const double arm_i = ri - 0.5 * overlap, arm_j = rj - 0.5 * overlap;
      const double nx = mid.nx[l], ny = mid.ny[l], nz = mid.nz[l];
      double sx = mid.sx[l], sy = mid.sy[l], sz = mid.sz[l];
      // Bond (linear_contact.h): a tension above the tensile strength breaks it and nothing
      // remains; a shear force above the shear strength breaks it and the contact goes on as
      // frictional if it still overlaps. An intact bond carries tension and does not slide.
      // The flags are doubles, 0 or 1, combined by arithmetic: GCC does not vectorize the
      // same logic written with bools here.
      const double was_bonded = kBonds ? in.bonded[l] : 0.0;
      const double fn = kn * overlap;
      const double m2 = sx * sx + sy * sy + sz * sz;
      const double tension_break = -fn > tensile ? was_bonded : 0.0;
      const double shear_break = m2 > shear2 ? was_bonded - tension_break : 0.0;
      const double bonded_now = was_bonded - tension_break - shear_break;
      // Frictional: never bonded, or just broken in shear, and overlapping.
      const double frictional = touching ? 1.0 - bonded_now - tension_break : 0.0;
      const bool carries = bonded_now + frictional != 0.0;
      // Coulomb limit.
      const double limit = mu * fn;
      const double slide = m2 > limit * limit ? limit / std::sqrt(m2) : 1.0;
      const double t = bonded_now != 0.0 ? 1.0 : (frictional != 0.0 ? slide : 0.0);
      sx *= t;
      sy *= t;
      sz *= t;
      const double fnt = carries ? fn : 0.0;
      shear_x[k] = sx;
      shear_y[k] = sy;
      shear_z[k] = sz;
      out.active[l] = bonded_now + frictional;
      out.bonded[l] = bonded_now;
      out.event[l] = tension_break + 2.0 * shear_break;
      out.fx[l] = sx - fnt * nx;
      out.fy[l] = sy - fnt * ny;
      out.fz[l] = sz - fnt * nz;
      const double lx = ny * sz - nz * sy, ly = nz * sx - nx * sz, lz = nx * sy - ny * sx;
      const double ti = carries ? arm_i : 0.0, tj = carries ? arm_j : 0.0;
      out.t1x[l] = lx * ti;
      out.t1y[l] = ly * ti;
      out.t1z[l] = lz * ti;
      out.t2x[l] = lx * tj;
      out.t2y[l] = ly * tj;
      out.t2z[l] = lz * tj;
    }
    // Flags, counts and the contribution records stay out of the vector loop.
    for (int l = 0; l < kPairBlock; ++l) {
      const long k = k0 + l;
      active[k] = out.active[l] != 0.0;
      if constexpr (kBonds) {
        bonded[k] = out.bonded[l] != 0.0;
        broke_tensile += out.event[l] == 1.0;
        broke_shear += out.event[l] == 2.0;
      }
    }
    ScatterBlock(out, records, own_slot + k0, incoming_slot + k0, path);
  }
  BondBreaks breaks;
  breaks.tensile = broke_tensile;
  breaks.shear = broke_shear;
  return breaks;
}

}  // namespace

BondBreaks UndampedPairForcesShare(const Particles& particles, const LinearContactParams& params,
                                   const BondStrength& bond, double dt, bool any_bonded,
                                   ContactList* list, PackedParticle* packed, bool rows_current,
                                   int thread, int team, long first_block, long end_block,
                                   SimdPath path) {
  return any_bonded ? UndampedPairForcesShare<true>(particles, params, bond, dt, list, packed,
                                                    rows_current, path, thread, team, first_block,
                                                    end_block)
                    : UndampedPairForcesShare<false>(particles, params, bond, dt, list, packed,
                                                     rows_current, path, thread, team, first_block,
                                                     end_block);
}

long PairBlocks(const ContactList& list) {
  return static_cast<long>((list.size() + kPairBlock - 1) / kPairBlock);
}

BondBreaks ComputeUndampedPairForces(const Particles& particles, const LinearContactParams& params,
                                     const BondStrength& bond, double dt, int threads,
                                     bool any_bonded, ContactList* list,
                                     std::vector<PackedParticle>* packed, bool rows_current,
                                     SimdPath path) {
  packed->resize(particles.size());  // allocates only when the particle count grows
  PackedParticle* rows = packed->data();
  const long blocks = PairBlocks(*list);
  long broke_tensile = 0, broke_shear = 0;
#pragma omp parallel num_threads(threads) reduction(+ : broke_tensile, broke_shear)
  {
    const int thread = omp_get_thread_num(), team = omp_get_num_threads();
    const BondBreaks share = UndampedPairForcesShare(
        particles, params, bond, dt, any_bonded, list, rows, rows_current, thread, team,
        blocks * thread / team, blocks * (thread + 1) / team, path);
    broke_tensile += share.tensile;
    broke_shear += share.shear;
  }
  BondBreaks breaks;
  breaks.tensile = broke_tensile;
  breaks.shear = broke_shear;
  return breaks;
}

}  // namespace triaxcal::kernel
