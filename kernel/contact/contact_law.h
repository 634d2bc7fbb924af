// A contact law is a set of sub-models, as in LAMMPS GRANULAR: normal (normal_models.h), damping
// (damping_models.h), tangential (tangential_models.h) with Coulomb's limit (coulomb_slip.h),
// rolling (rolling_models.h), twisting (none yet) and the contact bond (contact_bond.h). This
// file composes them into the law every force loop runs: the linear contact model and the linear
// contact bond of PFC 5 ("linear", "linearcbond"), with PFC's rolling resistance ("rrlinear")
// where the rolling friction is above 0. It serves particle-particle and particle-wall contacts
// alike (one set of physics, several geometries: contact_geometry.h).
//
// Law (docs/paper_facts.md, "contact model"), forces on the first body:
//   normal:  Fn = kn * overlap (compressive positive), plus a viscous dashpot -cn * vn with
//            cn = 2 zeta_n sqrt(m* kn). Unbonded contacts carry no tension: they exist only while
//            they touch.
//   shear:   incremental spring: Fs += ks * vt * dt, the history first carried into the current
//            contact frame: turned with the normal and with the pair's mean spin about it
//            (RotateShearHistory). Coulomb limit |Fs| <= mu * Fn (sliding). A shear dashpot
//            cs = 2 zeta_s sqrt(m* ks) acts while not sliding.
//   rolling: a moment M on the first body (-M on the second), incremented by k_r = f ks R^2
//            times the relative rotation in the tangent plane and held to mu_r R Fn
//            (rolling_models.h); none while the rolling friction mu_r is 0.
//   bond:    a bonded contact also carries tension (Fn < 0) and never slides. Tension above the
//            tensile strength breaks it and zeroes both forces; |Fs| above the shear strength
//            breaks it and the contact goes on as linear frictional.
//
// The law runs in stages, in this order, which each force loop calls (the scalar one in
// linear_contact.h, the SIMD pass in undamped_pair_kernel.cpp, the benchmark's reference loop):
//   1. geometry, relative velocity at the contact point and twist (contact_geometry.h);
//   2. TrialShear (and TrialRolling): the tangential (and rolling) springs before the limits;
//   3. Limit: the normal force, the bond's step and Coulomb's limit (LimitRolling: the rolling
//      limit);
//   4. the dashpots (scalar loop only: the SIMD pass runs undamped laws);
//   5. Load: force and torques on the two bodies (WithRollingMoment: the rolling moment's).
// The rolling stages run only where the law rolls (rolls()): without them the law is the linear
// one, bit for bit.
// The SIMD pass runs the stages in loops of their own, each over a block of contacts, so every
// stage is branch-free arithmetic on one contact's doubles (flags are doubles 0 or 1) that the
// compiler vectorizes lane by lane; the scalar loops call the same functions. One formula per
// sub-model, the same bits on every path (tests/kernel/contact_paths_test.cpp).
//
// A new law (Hertz-Mindlin) is new sub-models and a composition like
// LinearContactLaw with the same stages; the loops call the stages and need not change beyond
// naming the composition they run.
#pragma once

#include "kernel/contact/contact_bond.h"
#include "kernel/contact/contact_geometry.h"
#include "kernel/contact/coulomb_slip.h"
#include "kernel/contact/damping_models.h"
#include "kernel/contact/normal_models.h"
#include "kernel/contact/rolling_models.h"
#include "kernel/contact/tangential_models.h"
#include "kernel/core/vec3.h"

namespace triaxcal::kernel {

// The contact model: the linear springs (PFC's "linear") or Hertz-Mindlin's (PFC's "hertz",
// normal_models.h).
enum class ContactModelKind { kLinear, kHertz };

// Stiffness, friction and damping of one kind of contact (particle-particle or particle-wall).
// (Named for the linear law it first held; the Hertz law reads its own moduli below.)
struct LinearContactParams {
  // Normal stiffness kn, N/m.
  double normal_stiffness = 6e4;
  // Shear stiffness ks, N/m.
  double shear_stiffness = 6e4 / 1.33;
  // Coulomb friction coefficient mu (-).
  double friction = 0.5;
  // Viscous dashpots as fractions of critical damping (-); 0 = none (PFC's default).
  double normal_damping_ratio = 0.0;
  double shear_damping_ratio = 0.0;
  // Rolling friction mu_r (-): the rolling moment's limit is mu_r R Fn; 0 = no rolling
  // resistance (the linear law alone).
  double rolling_friction = 0.0;
  // The rolling stiffness over ks R^2 (-): k_r = factor ks R^2 (1 in PFC's rrlinear).
  double rolling_stiffness_factor = 1.0;
  // The model; Hertz-Mindlin (kHertz) takes the shear modulus G, Pa, and Poisson's ratio nu
  // (-) of the grains (a wall's: of the wall) in place of kn and ks.
  ContactModelKind model = ContactModelKind::kLinear;
  // Defaults: a soft quartz-like grain, G = 100 MPa, nu = 0.3 (used only with kHertz).
  double shear_modulus = 100e6;
  double poisson_ratio = 0.3;
  // The exponent alpha of Fn ~ delta^alpha (used only with kHertz): 3/2 is Hertz-Mindlin;
  // another value its power-law form (PowerLawContactScale, normal_models.h).
  double normal_exponent = kHertzExponent;

  bool hertz() const { return model == ContactModelKind::kHertz; }
  // Hertz's law in its power-law form (an exponent other than 3/2).
  bool power_law() const { return hertz() && normal_exponent != kHertzExponent; }
  // dFn / d(overlap) over the secant stiffness Fn / overlap: alpha (1 for the linear law).
  double TangentOverSecant() const { return hertz() ? normal_exponent : 1.0; }
  // The normal and shear stiffness coefficients: kn and ks, N/m, for the linear law; 4/3 E* and
  // 8 G*, N/m^2, for Hertz-Mindlin, whose stiffnesses are these times the contact radius
  // (StiffnessScale).
  StiffnessCoefficients Coefficients() const {
    return hertz() ? HertzCoefficients(shear_modulus, poisson_ratio)
                   : StiffnessCoefficients{normal_stiffness, shear_stiffness};
  }
  // The factor the coefficients take at overlap `overlap`, m, and effective radius R* (m): 1 for
  // the linear law, the Hertz contact radius a, m, for Hertz-Mindlin, R* (overlap / R*)^(alpha -
  // 1), m, for its power-law form.
  double StiffnessScale(double overlap, double effective_radius) const {
    if (power_law()) return PowerLawContactScale(overlap, effective_radius, normal_exponent);
    return hertz() ? HertzContactRadius(overlap, effective_radius) : 1.0;
  }
  // The elastic normal force at `overlap` (compressive positive), N.
  double NormalSpringForce(double overlap, double effective_radius) const {
    return Coefficients().normal * overlap * StiffnessScale(overlap, effective_radius);
  }
  // The secant normal stiffness Fn / delta, N/m, of a contact carrying `force` (N > 0) at
  // effective radius R* (m): kn for the linear law; for Hertz-Mindlin 4/3 E* sqrt(R* delta) at
  // the overlap delta = (Fn / (4/3 E* sqrt(R*)))^(2/3) that carries it. What a servo's speed cap
  // and the preparation's porosity model, sized for a linear kn, read of either law.
  double SecantNormalStiffness(double force, double effective_radius) const {
    if (!hertz()) return normal_stiffness;
    const double c = Coefficients().normal;
    if (power_law()) {
      // Fn = c R*^(2 - alpha) delta^alpha, solved for delta.
      const double a = normal_exponent;
      const double overlap = std::pow(force / (c * std::pow(effective_radius, 2.0 - a)), 1.0 / a);
      return c * PowerLawContactScale(overlap, effective_radius, a);
    }
    const double overlap = std::cbrt(std::pow(force / (c * std::sqrt(effective_radius)), 2.0));
    return c * HertzContactRadius(overlap, effective_radius);
  }
};

// One contact after the limits (stage 3). Flags are doubles, 0 or 1, so that the SIMD pass
// combines them by arithmetic and selects.
struct ContactOutcome {
  Vec3 shear;                 // shear force on the first body, N: the history for the next step
  double normal_force = 0.0;  // spring normal force where the contact carries force, else 0, N
  double active = 0.0;        // 1: the contact carries force (touching, or bonded)
  double bonded = 0.0;        // 1: the bond holds
  double event = 0.0;         // 0 none, 1 the bond broke in tension, 2 in shear (ContactEvent)
  double sliding = 0.0;       // 1: at Coulomb's limit
};

// Force on the first body, N (the second gets its opposite), and the torques on both, N m.
struct ContactLoad {
  Vec3 force, torque_first, torque_second;
};

class LinearContactLaw {
 public:
  // The sub-models' coefficients for a pass with time step `dt`, s (LAMMPS's coeffs_to_local).
  LinearContactLaw(const LinearContactParams& params, const BondStrength& bond, double dt)
      : normal_{params.Coefficients().normal},
        tangential_{params.Coefficients().shear, params.Coefficients().shear * dt},
        coulomb_{params.friction},
        damping_{params.normal_damping_ratio, params.shear_damping_ratio},
        bond_{bond.tensile, bond.shear * bond.shear},
        rolling_{params.rolling_friction, params.rolling_stiffness_factor * dt},
        shear_stiffness_(params.Coefficients().shear),
        hertz_(params.hertz()),
        power_law_(params.power_law()),
        normal_exponent_(params.normal_exponent),
        half_dt_(0.5 * dt) {}

  const HookeNormal& normal() const { return normal_; }
  // Whether the stiffnesses follow the Hertz contact radius (StiffnessScale).
  bool hertz() const { return hertz_; }
  // Whether they follow its power-law form (PowerLawContactScale), of exponent normal_exponent().
  bool power_law() const { return power_law_; }
  double normal_exponent() const { return normal_exponent_; }
  // The factor that turns the coefficients into this contact's stiffnesses: 1 for the linear
  // law; for Hertz-Mindlin a = sqrt(R* |overlap|), m, R* = r1 r2 / (r1 + r2) (a wall: r1); for
  // its power-law form R* (|overlap| / R*)^(alpha - 1).
  // Every stage below takes it; with 1 the products are the linear law's numbers, bit for bit.
  double StiffnessScale(double overlap, double effective_radius) const {
    if (power_law_) return PowerLawContactScale(overlap, effective_radius, normal_exponent_);
    return hertz_ ? HertzContactRadius(overlap, effective_radius) : 1.0;
  }
  // The contact's normal and shear stiffness, N/m, at stiffness scale `scale` (the dashpots').
  double NormalStiffness(double scale) const { return normal_.stiffness * scale; }
  double ShearStiffness(double scale) const { return shear_stiffness_ * scale; }
  const ViscousDamping& damping() const { return damping_; }
  // Half the time step, s: what TwistAngle takes.
  double half_dt() const { return half_dt_; }

  // Stage 2: the shear spring before the limits, N, from the stored one (ContactHistory), the
  // unit normal, the tangential relative velocity at the contact point, m/s, and the pair's twist
  // in this step (TwistAngle(..., half_dt())), rad.
  // `scale` is StiffnessScale's (1 for the linear law).
  Vec3 TrialShear(const Vec3& history, const Vec3& normal, const Vec3& tangential_velocity,
                  double twist, double scale = 1.0) const {
    return tangential_.Trial(history, normal, tangential_velocity, twist, scale);
  }

  // Whether the law carries a rolling moment (mu_r > 0); the loops skip the rolling stages
  // otherwise.
  bool rolls() const { return rolling_.friction > 0.0; }

  // Stage 2's rolling spring: the rolling moment on the first body before its limit, N m, from
  // the stored one, the unit normal, the two spins, rad/s (the second 0 for a wall), the twist
  // and the contact's effective radius, m (LinearRollingResistance::EffectiveRadius; a wall: r1).
  Vec3 TrialRolling(const Vec3& history, const Vec3& normal, const Vec3& spin_first,
                    const Vec3& spin_second, double twist, double effective_radius,
                    double scale = 1.0) const {
    return rolling_.Trial(history, normal, spin_first, spin_second, twist, shear_stiffness_ * scale,
                          effective_radius);
  }
  // Stage 3's rolling limit, after Limit: the moment to store and apply, N m.
  Vec3 LimitRolling(const Vec3& trial, const ContactOutcome& o, double effective_radius) const {
    return rolling_.Limit(trial, o.normal_force, effective_radius, o.active);
  }

  // Stage 3, from whether the bodies touch (Touching), whether they were bonded (0 or 1), the
  // overlap, m, and the trial shear force, N.
  // `scale` is StiffnessScale's (1 for the linear law).
  ContactOutcome Limit(bool touching, double was_bonded, double overlap, const Vec3& trial,
                       double scale = 1.0) const {
    const double fn = normal_.Force(overlap) * scale;
    const double shear2 = SquaredNorm(trial);
    const BondStep bond = bond_.Step(was_bonded, fn, shear2);
    // Frictional: never bonded, or just broken in shear, and touching.
    const double frictional = touching ? 1.0 - bond.bonded - bond.broke_in_tension : 0.0;
    const double limit = coulomb_.Limit(fn);
    const double slide = CoulombSlip::Scale(limit, shear2);
    // An intact bond keeps its spring whole; a frictional contact is held to the limit; a
    // contact that carries nothing forgets its spring.
    const double keep = bond.bonded != 0.0 ? 1.0 : (frictional != 0.0 ? slide : 0.0);
    ContactOutcome o;
    o.active = bond.bonded + frictional;
    o.bonded = bond.bonded;
    o.event = bond.broke_in_tension + 2.0 * bond.broke_in_shear;
    o.sliding = frictional != 0.0 && CoulombSlip::Slides(limit, shear2) ? 1.0 : 0.0;
    o.shear = trial * keep;
    o.normal_force = o.active != 0.0 ? fn : 0.0;
    return o;
  }

  // Stage 5: the load of a contact whose normal force is `normal_total` (N, compressive
  // positive) and whose shear force is `tangential` (N), dashpots included where they act. The
  // torques are the branch vectors crossed with the shear force; nothing for a contact that
  // carries no force (`active` 0).
  static ContactLoad Load(const ContactGeometry& g, double active, double normal_total,
                          const Vec3& tangential) {
    ContactLoad load;
    load.force = tangential - g.normal * normal_total;
    const Vec3 lever = Cross(g.normal, tangential);
    load.torque_first = lever * (active != 0.0 ? g.arm_first : 0.0);
    load.torque_second = lever * (active != 0.0 ? g.arm_second : 0.0);
    return load;
  }
  // Stage 5's rolling part: `load` with the rolling moment `moment` (N m) added to the first
  // body's torque and taken from the second's. (Returned, not updated through a pointer: GCC 12
  // left the SIMD pass's last loop scalar with the pointer.)
  static ContactLoad WithRollingMoment(const ContactLoad& load, const Vec3& moment) {
    return {load.force, load.torque_first + moment, load.torque_second - moment};
  }
  // The force on the first body of a contact that carries only a normal force, N: Load with no
  // shear force, whose torques are nil.
  static Vec3 NormalLoad(const ContactGeometry& g, double normal_total) {
    return g.normal * -normal_total;
  }

 private:
  HookeNormal normal_;
  LinearHistoryTangential tangential_;
  CoulombSlip coulomb_;
  ViscousDamping damping_;
  LinearContactBond bond_;
  LinearRollingResistance rolling_;
  double shear_stiffness_;  // ks, N/m (8 G*, N/m^2, for Hertz): the rolling stiffness follows it
  bool hertz_;
  bool power_law_;
  double normal_exponent_;
  double half_dt_;
};

}  // namespace triaxcal::kernel
