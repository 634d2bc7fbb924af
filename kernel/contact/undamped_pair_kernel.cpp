#include "kernel/contact/undamped_pair_kernel.h"

#include <omp.h>

#include <cmath>

namespace triaxcal::kernel {
namespace {

// How a pass computes the stiffness scale (LinearContactLaw::StiffnessScale): a template
// argument, so that each law's loops hold only its own arithmetic.
enum StiffnessScaleKind { kUnitScale = 0, kHertzScale = 1, kPowerLawScale = 2 };

// What one loop of a block's law passes to the next (see the loops).
struct alignas(64) BlockMiddle {
  double dist[kPairBlock], inv[kPairBlock];               // |x_j - x_i|, m, and 1 / it
  double sx[kPairBlock], sy[kPairBlock], sz[kPairBlock];  // shear spring before the limits, N
  double mx[kPairBlock], my[kPairBlock], mz[kPairBlock];  // rolling moment before its limit, N m
  double scale[kPairBlock];  // the stiffness scale (Hertz: the contact radius, m)
};

// Lane l of a block's components as a vector.
inline Vec3 Lane(const double* x, const double* y, const double* z, long l) {
  return Vec3(x[l], y[l], z[l]);
}

// Stage 5 of a pair: its load, with the rolling moment `rolling` where the law rolls. (One
// initialised value: a ContactLoad assigned inside the SIMD loop became an aggregate copy that
// GCC 12 does not vectorize.)
template <bool kRolling>
inline ContactLoad PairLoad(const ContactGeometry& g, const ContactOutcome& o,
                            const Vec3& rolling) {
  if constexpr (kRolling) {
    return LinearContactLaw::WithRollingMoment(
        LinearContactLaw::Load(g, o.active, o.normal_force, o.shear), rolling);
  } else {
    (void)rolling;
    return LinearContactLaw::Load(g, o.active, o.normal_force, o.shear);
  }
}

// kBonds = false when no pair is bonded: the bond arithmetic folds away (about 10 % of a step).
// kRolling = false when the law has no rolling friction: the rolling spring's arithmetic and its
// history's loads and stores fold away, and the pass is the linear law's, bit for bit.
// kScale: the stiffness scale's formula (StiffnessScaleKind); for the linear law the constant 1,
// which folds away.
// The pointers are this thread's own locals, which no store can alias.
// `law` is built once by the caller (its coefficients' divisions stay out of the loops).
// Inlined, with everything it calls here, into the two instruction sets' entry points below,
// whose target the loops are vectorized for. (Flattening them: always_inline on this function
// alone left the second and third loops scalar, "no vectype for stmt", on either target.)
template <bool kBonds, bool kRolling, int kScale>
inline BondBreaks PairForcesShare(const Particles& particles, const LinearContactLaw& law,
                                  ContactList* list, PackedParticle* __restrict packed,
                                  bool rows_current, SimdPath path, int thread, int team,
                                  long first_block, long end_block) {
  const long n = static_cast<long>(particles.size());
  const std::int32_t* __restrict first = list->first.data();
  const std::int32_t* __restrict second = list->second.data();
  double* __restrict shear_x = list->shear_x.data();
  double* __restrict shear_y = list->shear_y.data();
  double* __restrict shear_z = list->shear_z.data();
  double* __restrict rolling_x = list->rolling_x.data();
  double* __restrict rolling_y = list->rolling_y.data();
  double* __restrict rolling_z = list->rolling_z.data();
  std::uint8_t* __restrict active = list->active.data();
  std::uint8_t* __restrict bonded = list->bonded.data();
  Contribution* __restrict records = list->contribution.data();
  const std::int32_t* __restrict own_slot = list->own_slot.data();
  const std::int32_t* __restrict incoming_slot = list->incoming_slot.data();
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
    // The law's stages (contact_law.h) in three loops, each ending at a square root or a
    // division. As one loop, every lane chained sqrt -> div -> div -> sqrt -> div, the iterations
    // waited on those chains rather than overlapping them: the pass took ~9 % longer (233 vs
    // 213 us a step, 2.42 vs 2.55e7 particle-steps/s on 1 thread, Zen 5; perf put a quarter of
    // the loop on its last sqrt and div). What a later loop needs is passed in `mid` or
    // recomputed from the inputs by the same functions, so every value is what one loop would
    // compute, bit for bit.
    BlockMiddle mid;
#pragma omp simd
    for (int l = 0; l < kPairBlock; ++l) {
      const CentreDistance c = CentreDistanceOf(Lane(in.dx, in.dy, in.dz, l));
      mid.dist[l] = c.distance;
      mid.inv[l] = c.inverse;
    }
#pragma omp simd
    for (int l = 0; l < kPairBlock; ++l) {
      const long k = k0 + l;
      const ContactGeometry g = SphereSphereGeometry(Lane(in.dx, in.dy, in.dz, l), in.ri[l],
                                                     in.rj[l], {mid.dist[l], mid.inv[l]});
      const Vec3 wi = Lane(in.wix, in.wiy, in.wiz, l), wj = Lane(in.wjx, in.wjy, in.wjz, l);
      const Vec3 vrel = RelativeVelocity(Lane(in.dvx, in.dvy, in.dvz, l), wi, wj, g);
      const double twist = TwistAngle(wi, wj, g.normal, law.half_dt());
      const double effective_radius = LinearRollingResistance::EffectiveRadius(in.ri[l], in.rj[l]);
      double scale = 1.0;
      if constexpr (kScale == kHertzScale) scale = HertzContactRadius(g.overlap, effective_radius);
      if constexpr (kScale == kPowerLawScale) {
        scale = PowerLawContactScale(g.overlap, effective_radius, law.normal_exponent());
      }
      if constexpr (kScale != kUnitScale) mid.scale[l] = scale;
      const Vec3 trial = law.TrialShear(Lane(shear_x, shear_y, shear_z, k), g.normal,
                                        TangentialPart(vrel, g.normal), twist, scale);
      mid.sx[l] = trial.x;
      mid.sy[l] = trial.y;
      mid.sz[l] = trial.z;
      if constexpr (kRolling) {
        const Vec3 rolling = law.TrialRolling(Lane(rolling_x, rolling_y, rolling_z, k), g.normal,
                                              wi, wj, twist, effective_radius, scale);
        mid.mx[l] = rolling.x;
        mid.my[l] = rolling.y;
        mid.mz[l] = rolling.z;
      }
    }
#pragma omp simd
    for (int l = 0; l < kPairBlock; ++l) {
      const long k = k0 + l;
      const ContactGeometry g = SphereSphereGeometry(Lane(in.dx, in.dy, in.dz, l), in.ri[l],
                                                     in.rj[l], {mid.dist[l], mid.inv[l]});
      const ContactOutcome o =
          law.Limit(Touching(g.overlap), kBonds ? in.bonded[l] : 0.0, g.overlap,
                    Lane(mid.sx, mid.sy, mid.sz, l), kScale != kUnitScale ? mid.scale[l] : 1.0);
      const Vec3 rolling =
          kRolling ? law.LimitRolling(Lane(mid.mx, mid.my, mid.mz, l), o,
                                      LinearRollingResistance::EffectiveRadius(in.ri[l], in.rj[l]))
                   : Vec3();
      const ContactLoad load = PairLoad<kRolling>(g, o, rolling);
      shear_x[k] = o.shear.x;
      shear_y[k] = o.shear.y;
      shear_z[k] = o.shear.z;
      if constexpr (kRolling) {
        rolling_x[k] = rolling.x;
        rolling_y[k] = rolling.y;
        rolling_z[k] = rolling.z;
      }
      out.active[l] = o.active;
      out.bonded[l] = o.bonded;
      out.event[l] = o.event;
      out.fx[l] = load.force.x;
      out.fy[l] = load.force.y;
      out.fz[l] = load.force.z;
      out.t1x[l] = load.torque_first.x;
      out.t1y[l] = load.torque_first.y;
      out.t1z[l] = load.torque_first.z;
      out.t2x[l] = load.torque_second.x;
      out.t2y[l] = load.torque_second.y;
      out.t2z[l] = load.torque_second.z;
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

// The pass compiled for the build's own instruction set (SSE2 in a portable x86-64 build, the
// machine's in a -march=native one), with the portable pack, gather and scatter.
template <bool kBonds, bool kRolling, int kScale>
[[gnu::flatten]] BondBreaks PortablePairForces(const Particles& particles,
                                               const LinearContactLaw& law, ContactList* list,
                                               PackedParticle* packed, bool rows_current,
                                               int thread, int team, long first_block,
                                               long end_block) {
  return PairForcesShare<kBonds, kRolling, kScale>(particles, law, list, packed, rows_current,
                                                   SimdPath::kPortable, thread, team, first_block,
                                                   end_block);
}

#if defined(TRIAXCAL_HAVE_AVX_PATH)
// The same source compiled for AVX2 and FMA whatever the build's target (simd_path.h), with the
// AVX pack, gather and scatter. -ffp-contract=off holds here too: FMA is available, not used.
template <bool kBonds, bool kRolling, int kScale>
[[gnu::flatten]] TRIAXCAL_AVX_FUNCTION BondBreaks
AvxPairForces(const Particles& particles, const LinearContactLaw& law, ContactList* list,
              PackedParticle* packed, bool rows_current, int thread, int team, long first_block,
              long end_block) {
  return PairForcesShare<kBonds, kRolling, kScale>(particles, law, list, packed, rows_current,
                                                   SimdPath::kAvx, thread, team, first_block,
                                                   end_block);
}

// The same again for AVX-512: eight pairs a vector. On the 2-core Zen 5 host a portable build's
// `triaxcal bench` (1 thread, runs alternated) took 2.36e7 particle-steps/s with these and
// 1.91e7 with AvxPairForces (the pass 59 % and 67 % of a step), the -march=native build 2.30e7.
template <bool kBonds, bool kRolling, int kScale>
[[gnu::flatten]] TRIAXCAL_AVX512_FUNCTION BondBreaks
Avx512PairForces(const Particles& particles, const LinearContactLaw& law, ContactList* list,
                 PackedParticle* packed, bool rows_current, int thread, int team, long first_block,
                 long end_block) {
  return PairForcesShare<kBonds, kRolling, kScale>(particles, law, list, packed, rows_current,
                                                   SimdPath::kAvx512, thread, team, first_block,
                                                   end_block);
}
#endif

using Share = BondBreaks (*)(const Particles&, const LinearContactLaw&, ContactList*,
                             PackedParticle*, bool, int, int, long, long);

// Each path's twelve instances: with and without bonds, with and without rolling friction, and
// each stiffness scale (linear, Hertz-Mindlin, its power-law form).
constexpr Share kPortableShares[2][2][3] = {
    {{PortablePairForces<false, false, 0>, PortablePairForces<false, false, 1>,
      PortablePairForces<false, false, 2>},
     {PortablePairForces<false, true, 0>, PortablePairForces<false, true, 1>,
      PortablePairForces<false, true, 2>}},
    {{PortablePairForces<true, false, 0>, PortablePairForces<true, false, 1>,
      PortablePairForces<true, false, 2>},
     {PortablePairForces<true, true, 0>, PortablePairForces<true, true, 1>,
      PortablePairForces<true, true, 2>}}};
#if defined(TRIAXCAL_HAVE_AVX_PATH)
constexpr Share kAvxShares[2][2][3] = {
    {{AvxPairForces<false, false, 0>, AvxPairForces<false, false, 1>,
      AvxPairForces<false, false, 2>},
     {AvxPairForces<false, true, 0>, AvxPairForces<false, true, 1>, AvxPairForces<false, true, 2>}},
    {{AvxPairForces<true, false, 0>, AvxPairForces<true, false, 1>, AvxPairForces<true, false, 2>},
     {AvxPairForces<true, true, 0>, AvxPairForces<true, true, 1>, AvxPairForces<true, true, 2>}}};
constexpr Share kAvx512Shares[2][2][3] = {
    {{Avx512PairForces<false, false, 0>, Avx512PairForces<false, false, 1>,
      Avx512PairForces<false, false, 2>},
     {Avx512PairForces<false, true, 0>, Avx512PairForces<false, true, 1>,
      Avx512PairForces<false, true, 2>}},
    {{Avx512PairForces<true, false, 0>, Avx512PairForces<true, false, 1>,
      Avx512PairForces<true, false, 2>},
     {Avx512PairForces<true, true, 0>, Avx512PairForces<true, true, 1>,
      Avx512PairForces<true, true, 2>}}};
#endif

}  // namespace

BondBreaks UndampedPairForcesShare(const Particles& particles, const LinearContactParams& params,
                                   const BondStrength& bond, double dt, bool any_bonded,
                                   ContactList* list, PackedParticle* packed, bool rows_current,
                                   int thread, int team, long first_block, long end_block,
                                   SimdPath path) {
  const LinearContactLaw law(params, bond, dt);
  const int scale = law.power_law() ? kPowerLawScale : (law.hertz() ? kHertzScale : kUnitScale);
  Share share = kPortableShares[any_bonded][law.rolls()][scale];
#if defined(TRIAXCAL_HAVE_AVX_PATH)
  if (path == SimdPath::kAvx) share = kAvxShares[any_bonded][law.rolls()][scale];
  if (path == SimdPath::kAvx512) share = kAvx512Shares[any_bonded][law.rolls()][scale];
#endif
  return share(particles, law, list, packed, rows_current, thread, team, first_block, end_block);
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
