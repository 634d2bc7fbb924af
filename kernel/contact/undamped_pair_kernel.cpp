#include "kernel/contact/undamped_pair_kernel.h"

#include <algorithm>
#include <cmath>

#include "kernel/core/avx_transpose.h"

namespace triaxcal::kernel {
namespace {

// One block's particle data, gathered into lanes so the arithmetic below runs on whole vectors.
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

// Copies the state the pass reads into per-particle rows (PackedParticle), particles
// [begin, end).
void PackParticles(const Particles& particles, long begin, long end, PackedParticle* packed) {
  const Vec3* __restrict pos = particles.position.data();
  const Vec3* __restrict vel = particles.velocity.data();
  const Vec3* __restrict omega = particles.angular_velocity.data();
  const double* __restrict radius = particles.radius.data();
  long i = begin;
#if defined(__AVX__)
  // A 4-wide load at a Vec3 reads the next particle's x too, which the blend replaces: safe for
  // every particle but the array's last, which the scalar loop below copies. (GCC's own
  // vectorization of the scalar loop shuffles and spills: this is several times faster.)
  const long last = static_cast<long>(particles.size()) - 1;
  const __m256d zero = _mm256_setzero_pd();
  for (; i < std::min(end, last); ++i) {
    _mm256_store_pd(&packed[i].x, _mm256_blend_pd(_mm256_loadu_pd(&pos[i].x),
                                                  _mm256_broadcast_sd(radius + i), 0b1000));
    _mm256_store_pd(&packed[i].vx, _mm256_blend_pd(_mm256_loadu_pd(&vel[i].x), zero, 0b1000));
    _mm256_store_pd(&packed[i].wx, _mm256_blend_pd(_mm256_loadu_pd(&omega[i].x), zero, 0b1000));
  }
#endif
  for (; i < end; ++i) {
    packed[i] = {pos[i].x, pos[i].y, pos[i].z,   radius[i],  vel[i].x,   vel[i].y,
                 vel[i].z, 0.0,      omega[i].x, omega[i].y, omega[i].z, 0.0};
  }
}

// Fills `in` (all but the bond flags) for the block's pairs (first[l], second[l]), l < 8.
// Both versions compute the same differences of the same values: bitwise the same input.
#if defined(__AVX__)
void GatherBlock(const PackedParticle* __restrict p, const std::int32_t* __restrict first,
                 const std::int32_t* __restrict second, BlockInput* __restrict in) {
  for (int l0 = 0; l0 < kPairBlock; l0 += 4) {
    const PackedParticle* a[4] = {p + first[l0], p + first[l0 + 1], p + first[l0 + 2],
                                  p + first[l0 + 3]};
    const PackedParticle* b[4] = {p + second[l0], p + second[l0 + 1], p + second[l0 + 2],
                                  p + second[l0 + 3]};
    // Rows of the four particles transposed into one register per component.
    __m256d xi, yi, zi, ri, xj, yj, zj, rj;
    Transpose4(_mm256_load_pd(&a[0]->x), _mm256_load_pd(&a[1]->x), _mm256_load_pd(&a[2]->x),
               _mm256_load_pd(&a[3]->x), &xi, &yi, &zi, &ri);
    Transpose4(_mm256_load_pd(&b[0]->x), _mm256_load_pd(&b[1]->x), _mm256_load_pd(&b[2]->x),
               _mm256_load_pd(&b[3]->x), &xj, &yj, &zj, &rj);
    _mm256_store_pd(in->dx + l0, _mm256_sub_pd(xj, xi));
    _mm256_store_pd(in->dy + l0, _mm256_sub_pd(yj, yi));
    _mm256_store_pd(in->dz + l0, _mm256_sub_pd(zj, zi));
    _mm256_store_pd(in->ri + l0, ri);
    _mm256_store_pd(in->rj + l0, rj);
    // Velocities are only used as differences: subtract the rows, then transpose once.
    __m256d dvx, dvy, dvz, unused;
    Transpose4(_mm256_sub_pd(_mm256_load_pd(&b[0]->vx), _mm256_load_pd(&a[0]->vx)),
               _mm256_sub_pd(_mm256_load_pd(&b[1]->vx), _mm256_load_pd(&a[1]->vx)),
               _mm256_sub_pd(_mm256_load_pd(&b[2]->vx), _mm256_load_pd(&a[2]->vx)),
               _mm256_sub_pd(_mm256_load_pd(&b[3]->vx), _mm256_load_pd(&a[3]->vx)), &dvx, &dvy,
               &dvz, &unused);
    _mm256_store_pd(in->dvx + l0, dvx);
    _mm256_store_pd(in->dvy + l0, dvy);
    _mm256_store_pd(in->dvz + l0, dvz);
    __m256d wix, wiy, wiz, wjx, wjy, wjz;
    Transpose4(_mm256_load_pd(&a[0]->wx), _mm256_load_pd(&a[1]->wx), _mm256_load_pd(&a[2]->wx),
               _mm256_load_pd(&a[3]->wx), &wix, &wiy, &wiz, &unused);
    Transpose4(_mm256_load_pd(&b[0]->wx), _mm256_load_pd(&b[1]->wx), _mm256_load_pd(&b[2]->wx),
               _mm256_load_pd(&b[3]->wx), &wjx, &wjy, &wjz, &unused);
    _mm256_store_pd(in->wix + l0, wix);
    _mm256_store_pd(in->wiy + l0, wiy);
    _mm256_store_pd(in->wiz + l0, wiz);
    _mm256_store_pd(in->wjx + l0, wjx);
    _mm256_store_pd(in->wjy + l0, wjy);
    _mm256_store_pd(in->wjz + l0, wjz);
  }
}
#else
void GatherBlock(const PackedParticle* __restrict p, const std::int32_t* __restrict first,
                 const std::int32_t* __restrict second, BlockInput* __restrict in) {
  for (int l = 0; l < kPairBlock; ++l) {
    const PackedParticle& a = p[first[l]];
    const PackedParticle& b = p[second[l]];
    in->dx[l] = b.x - a.x;
    in->dy[l] = b.y - a.y;
    in->dz[l] = b.z - a.z;
    in->ri[l] = a.radius;
    in->rj[l] = b.radius;
    in->dvx[l] = b.vx - a.vx;
    in->dvy[l] = b.vy - a.vy;
    in->dvz[l] = b.vz - a.vz;
    in->wix[l] = a.wx;
    in->wiy[l] = a.wy;
    in->wiz[l] = a.wz;
    in->wjx[l] = b.wx;
    in->wjy[l] = b.wy;
    in->wjz[l] = b.wz;
  }
}
#endif

// Writes the block's contributions: (f, t1) to each pair's first particle's slot, (-f, t2) to
// its second's. Both versions store the same values.
#if defined(__AVX__)
void ScatterBlock(const BlockOutput& out, const std::int32_t* __restrict slot_first,
                  const std::int32_t* __restrict slot_second, Contribution* __restrict slot) {
  const __m256d sign = _mm256_set1_pd(-0.0);
  for (int l0 = 0; l0 < kPairBlock; l0 += 4) {
    const __m256d fx = _mm256_load_pd(out.fx + l0), fy = _mm256_load_pd(out.fy + l0),
                  fz = _mm256_load_pd(out.fz + l0);
    // Rows (fx, fy, fz, tx) and (ty, tz) of a Contribution, one per lane.
    __m256d row[4];
    __m128d rest[4];
    Transpose4(fx, fy, fz, _mm256_load_pd(out.t1x + l0), &row[0], &row[1], &row[2], &row[3]);
    Interleave2(_mm256_load_pd(out.t1y + l0), _mm256_load_pd(out.t1z + l0), &rest[0], &rest[1],
                &rest[2], &rest[3]);
    for (int q = 0; q < 4; ++q) {
      Contribution* c = slot + slot_first[l0 + q];
      _mm256_storeu_pd(&c->fx, row[q]);
      _mm_storeu_pd(&c->ty, rest[q]);
    }
    // The second particle gets -f: a sign flip, as the scalar negation is.
    Transpose4(_mm256_xor_pd(fx, sign), _mm256_xor_pd(fy, sign), _mm256_xor_pd(fz, sign),
               _mm256_load_pd(out.t2x + l0), &row[0], &row[1], &row[2], &row[3]);
    Interleave2(_mm256_load_pd(out.t2y + l0), _mm256_load_pd(out.t2z + l0), &rest[0], &rest[1],
                &rest[2], &rest[3]);
    for (int q = 0; q < 4; ++q) {
      Contribution* c = slot + slot_second[l0 + q];
      _mm256_storeu_pd(&c->fx, row[q]);
      _mm_storeu_pd(&c->ty, rest[q]);
    }
  }
}
#else
void ScatterBlock(const BlockOutput& out, const std::int32_t* __restrict slot_first,
                  const std::int32_t* __restrict slot_second, Contribution* __restrict slot) {
  for (int l = 0; l < kPairBlock; ++l) {
    slot[slot_first[l]] = {out.fx[l], out.fy[l], out.fz[l], out.t1x[l], out.t1y[l], out.t1z[l]};
    slot[slot_second[l]] = {-out.fx[l], -out.fy[l], -out.fz[l], out.t2x[l], out.t2y[l], out.t2z[l]};
  }
}
#endif

// kBonds = false when no pair is bonded: the bond arithmetic folds away (about 10 % of the pass).
template <bool kBonds>
BondBreaks UndampedPairForces(const Particles& particles, const LinearContactParams& params,
                              const BondStrength& bond, double dt, int threads, ContactList* list,
                              std::vector<PackedParticle>* packed_particles) {
  const long n = static_cast<long>(particles.size());
  packed_particles->resize(particles.size());  // allocates only when the particle count grows
  PackedParticle* __restrict packed = packed_particles->data();
  const std::int32_t* __restrict first = list->first.data();
  const std::int32_t* __restrict second = list->second.data();
  double* __restrict shear_x = list->shear_x.data();
  double* __restrict shear_y = list->shear_y.data();
  double* __restrict shear_z = list->shear_z.data();
  std::uint8_t* __restrict active = list->active.data();
  std::uint8_t* __restrict bonded = list->bonded.data();
  const std::int32_t* __restrict slot_first = list->slot_first.data();
  const std::int32_t* __restrict slot_second = list->slot_second.data();
  Contribution* __restrict slot = list->contribution.data();
  // Whole blocks: the arrays are padded (ContactList::Resize), so no pair is left for a
  // differently compiled remainder loop.
  const long blocks = static_cast<long>((list->size() + kPairBlock - 1) / kPairBlock);
  const double kn = params.normal_stiffness, ks_dt = params.shear_stiffness * dt;
  const double mu = params.friction;
  const double tensile = bond.tensile, shear2 = bond.shear * bond.shear;
  long broke_tensile = 0, broke_shear = 0;

#pragma omp parallel num_threads(threads)                                                      \
    firstprivate(packed, first, second, shear_x, shear_y, shear_z, active, bonded, slot_first, \
                 slot_second, slot, kn, ks_dt, mu, tensile, shear2)
  {
    // Each thread packs an equal share of the particles; the barrier at the end of the loop
    // makes every row visible before any pair reads it.
#pragma omp for schedule(static)
    for (long c = 0; c < threads; ++c) {
      PackParticles(particles, n * c / threads, n * (c + 1) / threads, packed);
    }
#pragma omp for schedule(static) reduction(+ : broke_tensile, broke_shear)
    for (long b = 0; b < blocks; ++b) {
      const long k0 = b * kPairBlock;
      BlockInput in;
      BlockOutput out;
      GatherBlock(packed, first + k0, second + k0, &in);
      if constexpr (kBonds) {
        for (int l = 0; l < kPairBlock; ++l) in.bonded[l] = bonded[k0 + l] ? 1.0 : 0.0;
      }
#pragma omp simd
      for (int l = 0; l < kPairBlock; ++l) {
        const long k = k0 + l;
        const double dx = in.dx[l], dy = in.dy[l], dz = in.dz[l];
        const double ri = in.ri[l], rj = in.rj[l];
        const double dist2 = dx * dx + dy * dy + dz * dz;
        const double reach = ri + rj;
        const bool touching = dist2 < reach * reach;
        const double dist = std::sqrt(dist2);
        const double inv = 1.0 / dist;
        const double nx = dx * inv, ny = dy * inv, nz = dz * inv;
        const double overlap = reach - dist;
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
        double sx = shear_x[k], sy = shear_y[k], sz = shear_z[k];
        const double off = sx * nx + sy * ny + sz * nz;
        const double s2 = sx * sx + sy * sy + sz * sz;
        const double keep = s2 > 0.0 ? 1.0 + 0.5 * off * off / s2 : 1.0;
        sx = (sx - off * nx) * keep + ks_dt * (vx - vn * nx);
        sy = (sy - off * ny) * keep + ks_dt * (vy - vn * ny);
        sz = (sz - off * nz) * keep + ks_dt * (vz - vn * nz);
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
      // Flags, counts and the scatter to the particles' slots stay out of the vector loop.
      for (int l = 0; l < kPairBlock; ++l) {
        const long k = k0 + l;
        active[k] = out.active[l] != 0.0;
        if constexpr (kBonds) {
          bonded[k] = out.bonded[l] != 0.0;
          broke_tensile += out.event[l] == 1.0;
          broke_shear += out.event[l] == 2.0;
        }
      }
      ScatterBlock(out, slot_first + k0, slot_second + k0, slot);
    }
  }
  BondBreaks breaks;
  breaks.tensile = broke_tensile;
  breaks.shear = broke_shear;
  return breaks;
}

}  // namespace

BondBreaks ComputeUndampedPairForces(const Particles& particles, const LinearContactParams& params,
                                     const BondStrength& bond, double dt, int threads,
                                     bool any_bonded, ContactList* list,
                                     std::vector<PackedParticle>* packed) {
  return any_bonded ? UndampedPairForces<true>(particles, params, bond, dt, threads, list, packed)
                    : UndampedPairForces<false>(particles, params, bond, dt, threads, list, packed);
}

}  // namespace triaxcal::kernel
