#include "kernel/state/leapfrog_update.h"

#include <algorithm>
#include <cmath>

#if defined(TRIAXCAL_HAVE_AVX_PATH)
#include <immintrin.h>
#endif

namespace triaxcal::kernel {
namespace {

// a * b + c rounded once, as the vector path's FMA instructions round it, in every build: so a
// portable build gives the same bits as a native one. (One FMA instruction where the target
// has it; elsewhere a correctly rounded library call, slower but only in the update.)
inline double MulAdd(double a, double b, double c) { return std::fma(a, b, c); }

// The largest of the block's squared displacements, from its components d[3 k + c].
inline double LargestSquare(const double* d, long count) {
  double largest = 0.0;
  for (long k = 0; k < count; ++k) {
    const double* dk = d + 3 * k;
    largest = std::max(largest, MulAdd(dk[2], dk[2], MulAdd(dk[1], dk[1], dk[0] * dk[0])));
  }
  return largest;
}

// The components of particle i's 3-vectors; those of the particles after it follow on.
struct Components {
  double* f;
  const double* t;
  double* v;
  double* w;
  double* x;
  const double* x0;
};

Components ComponentsAt(const MotionArrays& a, long i) {
  return {&a.force[i].x,    &a.torque[i].x,   &a.velocity[i].x, &a.angular_velocity[i].x,
          &a.position[i].x, &a.reference[i].x};
}

double MoveScalar(const MotionArrays& a, const MotionParams& m, long first, long count) {
  const double gravity[3] = {m.gravity.x, m.gravity.y, m.gravity.z};
  const bool has_gravity = gravity[0] != 0.0 || gravity[1] != 0.0 || gravity[2] != 0.0;
  double displacement[3 * kMoveBlock];
  for (long k = 0; k < count; ++k) {
    const long i = first + k;
    const auto [f, t, v, w, x, x0] = ComponentsAt(a, i);
    // Without gravity no mass (a division) is needed.
    const double mass = has_gravity ? 1.0 / a.inv_mass[i] : 0.0;
    const double dv = a.inv_mass[i] * m.dt, dw = a.inv_inertia[i] * m.dt;
    for (int c = 0; c < 3; ++c) {
      f[c] = MulAdd(gravity[c], mass, f[c]);
      v[c] = MulAdd(LocallyDamped(f[c], v[c], m.local_damping), dv, v[c]);
      w[c] = MulAdd(LocallyDamped(t[c], w[c], m.local_damping), dw, w[c]);
      x[c] = MulAdd(v[c], m.dt, x[c]);
      displacement[3 * k + c] = x[c] - x0[c];
    }
    if (a.rows != nullptr) {
      a.rows[i] = {x[0], x[1], x[2], a.radius[i], v[0], v[1], v[2], 0.0, w[0], w[1], w[2], 0.0};
    }
  }
  return LargestSquare(displacement, count);
}

#if defined(TRIAXCAL_HAVE_AVX_PATH)
// Four particles' 3-vectors are twelve consecutive doubles, three registers; a per-particle
// value (d0, d1, d2, d3) is spread to match them as (d0 d0 d0 d1), (d1 d1 d2 d2), (d2 d3 d3 d3).
struct Spread {
  __m256d lo, mid, hi;
  TRIAXCAL_AVX_FUNCTION explicit Spread(__m256d d)
      : lo(_mm256_permute4x64_pd(d, 0x40)),
        mid(_mm256_permute4x64_pd(d, 0xA5)),
        hi(_mm256_permute4x64_pd(d, 0xFE)) {}
};

TRIAXCAL_AVX_FUNCTION inline __m256d LocallyDamped(__m256d f, __m256d v, __m256d alpha) {
  const __m256d sign = _mm256_set1_pd(-0.0);
  // copysign(alpha |f|, v): alpha |f| has no sign bit, so OR in v's.
  const __m256d reduction =
      _mm256_or_pd(_mm256_mul_pd(alpha, _mm256_andnot_pd(sign, f)), _mm256_and_pd(v, sign));
  const __m256d moving = _mm256_cmp_pd(v, _mm256_setzero_pd(), _CMP_NEQ_UQ);  // as v != 0.0
  return _mm256_sub_pd(f, _mm256_and_pd(moving, reduction));
}

// Four particles' rows from their 3-vectors as three registers r0 = (a0 a1 a2 b0), r1 = (b1 b2 c0
// c1), r2 = (c2 d0 d1 d2) (as the update holds them): (a0 a1 a2 .), (b0 b1 b2 .), ... with lane 3
// set to `last` (a per-particle value, one per lane).
TRIAXCAL_AVX_FUNCTION inline void RowsOfFour(__m256d r0, __m256d r1, __m256d r2, __m256d last,
                                             __m256d* rows) {
  const __m256d b = _mm256_permute4x64_pd(_mm256_permute2f128_pd(r0, r1, 0x21), 0xF9);
  const __m256d c = _mm256_permute2f128_pd(r1, r2, 0x21);
  const __m256d d = _mm256_permute4x64_pd(r2, 0xF9);
  rows[0] = _mm256_blend_pd(r0, _mm256_permute4x64_pd(last, 0x00), 0b1000);
  rows[1] = _mm256_blend_pd(b, _mm256_permute4x64_pd(last, 0x55), 0b1000);
  rows[2] = _mm256_blend_pd(c, _mm256_permute4x64_pd(last, 0xAA), 0b1000);
  rows[3] = _mm256_blend_pd(d, _mm256_permute4x64_pd(last, 0xFF), 0b1000);
}

TRIAXCAL_AVX_FUNCTION double MoveFour(const MotionArrays& a, const MotionParams& m, long first) {
  const bool has_gravity = m.gravity.x != 0.0 || m.gravity.y != 0.0 || m.gravity.z != 0.0;
  const __m256d dt = _mm256_set1_pd(m.dt), alpha = _mm256_set1_pd(m.local_damping);
  const __m256d inv_mass = _mm256_loadu_pd(a.inv_mass + first);
  const Spread dv(_mm256_mul_pd(inv_mass, dt));
  const Spread dw(_mm256_mul_pd(_mm256_loadu_pd(a.inv_inertia + first), dt));
  const Spread mass(has_gravity ? _mm256_div_pd(_mm256_set1_pd(1.0), inv_mass)
                                : _mm256_setzero_pd());
  const __m256d gravity[3] = {_mm256_setr_pd(m.gravity.x, m.gravity.y, m.gravity.z, m.gravity.x),
                              _mm256_setr_pd(m.gravity.y, m.gravity.z, m.gravity.x, m.gravity.y),
                              _mm256_setr_pd(m.gravity.z, m.gravity.x, m.gravity.y, m.gravity.z)};
  const __m256d dv_of[3] = {dv.lo, dv.mid, dv.hi}, dw_of[3] = {dw.lo, dw.mid, dw.hi};
  const __m256d mass_of[3] = {mass.lo, mass.mid, mass.hi};
  const auto [f, t, v, w, x, x0] = ComponentsAt(a, first);
  alignas(32) double displacement[3 * kMoveBlock];
  __m256d x_rows[3], v_rows[3], w_rows[3];
  for (int r = 0; r < 3; ++r) {
    const int o = 4 * r;
    const __m256d fr = _mm256_fmadd_pd(gravity[r], mass_of[r], _mm256_loadu_pd(f + o));
    _mm256_storeu_pd(f + o, fr);
    const __m256d vr = _mm256_loadu_pd(v + o), wr = _mm256_loadu_pd(w + o);
    const __m256d v_new = _mm256_fmadd_pd(LocallyDamped(fr, vr, alpha), dv_of[r], vr);
    const __m256d w_new =
        _mm256_fmadd_pd(LocallyDamped(_mm256_loadu_pd(t + o), wr, alpha), dw_of[r], wr);
    const __m256d x_new = _mm256_fmadd_pd(v_new, dt, _mm256_loadu_pd(x + o));
    _mm256_storeu_pd(v + o, v_new);
    _mm256_storeu_pd(w + o, w_new);
    _mm256_storeu_pd(x + o, x_new);
    _mm256_store_pd(displacement + o, _mm256_sub_pd(x_new, _mm256_loadu_pd(x0 + o)));
    x_rows[r] = x_new;
    v_rows[r] = v_new;
    w_rows[r] = w_new;
  }
  if (a.rows != nullptr) {
    __m256d x[4], v[4], w[4];
    const __m256d zero = _mm256_setzero_pd();
    RowsOfFour(x_rows[0], x_rows[1], x_rows[2], _mm256_loadu_pd(a.radius + first), x);
    RowsOfFour(v_rows[0], v_rows[1], v_rows[2], zero, v);
    RowsOfFour(w_rows[0], w_rows[1], w_rows[2], zero, w);
    for (int k = 0; k < 4; ++k) {
      PackedParticle* row = a.rows + first + k;
      _mm256_store_pd(&row->x, x[k]);
      _mm256_store_pd(&row->vx, v[k]);
      _mm256_store_pd(&row->wx, w[k]);
    }
  }
  return LargestSquare(displacement, kMoveBlock);
}
#endif

}  // namespace

double MoveParticleBlock(const MotionArrays& a, const MotionParams& m, long first, long count,
                         SimdPath path) {
#if defined(TRIAXCAL_HAVE_AVX_PATH)
  if (UsesAvxIntrinsics(path) && count == kMoveBlock) return MoveFour(a, m, first);
#endif
  (void)path;
  return MoveScalar(a, m, first, count);
}

}  // namespace triaxcal::kernel
