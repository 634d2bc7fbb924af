#include "kernel/contact/pair_block_io.h"

#include <algorithm>

#include "kernel/core/avx_transpose.h"

#if defined(TRIAXCAL_HAVE_AVX_PATH)
#include <immintrin.h>
#endif

namespace triaxcal::kernel {
namespace {

void PackPortable(const Particles& particles, long begin, long end, PackedParticle* packed) {
  const Vec3* __restrict pos = particles.position.data();
  const Vec3* __restrict vel = particles.velocity.data();
  const Vec3* __restrict omega = particles.angular_velocity.data();
  const double* __restrict radius = particles.radius.data();
  for (long i = begin; i < end; ++i) {
    packed[i] = {pos[i].x, pos[i].y, pos[i].z,   radius[i],  vel[i].x,   vel[i].y,
                 vel[i].z, 0.0,      omega[i].x, omega[i].y, omega[i].z, 0.0};
  }
}

// The portable versions: plain loops over the block's lanes.
void GatherPortable(const PackedParticle* __restrict p, const std::int32_t* __restrict first,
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

void ScatterPortable(const BlockOutput& out, Contribution* __restrict records,
                     const std::int32_t* __restrict own_slot,
                     const std::int32_t* __restrict incoming_slot) {
  for (int l = 0; l < kPairBlock; ++l) {
    records[own_slot[l]] = {out.fx[l], out.fy[l], out.fz[l], out.t1x[l], out.t1y[l], out.t1z[l]};
    records[incoming_slot[l]] = {-out.fx[l], -out.fy[l], -out.fz[l],
                                 out.t2x[l], out.t2y[l], out.t2z[l]};
  }
}

#if defined(TRIAXCAL_HAVE_AVX_PATH)
// (GCC's own vectorization of PackPortable shuffles and spills: this is several times faster.)
TRIAXCAL_AVX_FUNCTION void PackAvx(const Particles& particles, long begin, long end,
                                   PackedParticle* packed) {
  const Vec3* __restrict pos = particles.position.data();
  const Vec3* __restrict vel = particles.velocity.data();
  const Vec3* __restrict omega = particles.angular_velocity.data();
  const double* __restrict radius = particles.radius.data();
  // A 4-wide load at a Vec3 reads the next particle's x too, which the blend replaces: safe for
  // every particle but the array's last, which the portable version copies.
  const long last = static_cast<long>(particles.size()) - 1;
  const __m256d zero = _mm256_setzero_pd();
  long i = begin;
  for (; i < std::min(end, last); ++i) {
    _mm256_store_pd(&packed[i].x, _mm256_blend_pd(_mm256_loadu_pd(&pos[i].x),
                                                  _mm256_broadcast_sd(radius + i), 0b1000));
    _mm256_store_pd(&packed[i].vx, _mm256_blend_pd(_mm256_loadu_pd(&vel[i].x), zero, 0b1000));
    _mm256_store_pd(&packed[i].wx, _mm256_blend_pd(_mm256_loadu_pd(&omega[i].x), zero, 0b1000));
  }
  PackPortable(particles, i, end, packed);
}

// Four pairs at a time: rows loaded whole, transposed into one register per component.
TRIAXCAL_AVX_FUNCTION void GatherAvx(const PackedParticle* __restrict p,
                                     const std::int32_t* __restrict first,
                                     const std::int32_t* __restrict second,
                                     BlockInput* __restrict in) {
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

// Four pairs at a time: component registers transposed back into Contribution rows.
TRIAXCAL_AVX_FUNCTION void ScatterAvx(const BlockOutput& out, Contribution* __restrict records,
                                      const std::int32_t* __restrict own_slot,
                                      const std::int32_t* __restrict incoming_slot) {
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
      Contribution* c = &records[own_slot[l0 + q]];
      _mm256_storeu_pd(&c->fx, row[q]);
      _mm_storeu_pd(&c->ty, rest[q]);
    }
    // The second particle gets -f: a sign flip, as the scalar negation is.
    Transpose4(_mm256_xor_pd(fx, sign), _mm256_xor_pd(fy, sign), _mm256_xor_pd(fz, sign),
               _mm256_load_pd(out.t2x + l0), &row[0], &row[1], &row[2], &row[3]);
    Interleave2(_mm256_load_pd(out.t2y + l0), _mm256_load_pd(out.t2z + l0), &rest[0], &rest[1],
                &rest[2], &rest[3]);
    for (int q = 0; q < 4; ++q) {
      Contribution* c = &records[incoming_slot[l0 + q]];
      _mm256_storeu_pd(&c->fx, row[q]);
      _mm_storeu_pd(&c->ty, rest[q]);
    }
  }
}
#endif  // TRIAXCAL_HAVE_AVX_PATH

}  // namespace

void PackParticles(const Particles& particles, long begin, long end, PackedParticle* packed,
                   SimdPath path) {
#if defined(TRIAXCAL_HAVE_AVX_PATH)
  if (UsesAvxIntrinsics(path)) return PackAvx(particles, begin, end, packed);
#endif
  (void)path;
  PackPortable(particles, begin, end, packed);
}

void GatherBlock(const PackedParticle* packed, const std::int32_t* first,
                 const std::int32_t* second, BlockInput* in, SimdPath path) {
#if defined(TRIAXCAL_HAVE_AVX_PATH)
  if (UsesAvxIntrinsics(path)) return GatherAvx(packed, first, second, in);
#endif
  (void)path;
  GatherPortable(packed, first, second, in);
}

void ScatterBlock(const BlockOutput& out, Contribution* records, const std::int32_t* own_slot,
                  const std::int32_t* incoming_slot, SimdPath path) {
#if defined(TRIAXCAL_HAVE_AVX_PATH)
  if (UsesAvxIntrinsics(path)) return ScatterAvx(out, records, own_slot, incoming_slot);
#endif
  (void)path;
  ScatterPortable(out, records, own_slot, incoming_slot);
}

}  // namespace triaxcal::kernel
