// The linear contact model and the linear contact bond of PFC 5 ("linear", "linearcbond"),
// written once as a pure function of one contact's kinematics and history. The same function
// serves particle-particle and particle-wall contacts (LAMMPS GRANULAR style: one set of
// physics, two geometries). The loops that call it live in kernel/engine.cpp.
//
// Conventions. The contact joins a "first" body (a particle) and a "second" body (a particle or a
// wall). `normal` is the unit vector from the first body's centre towards the second body.
// `overlap` is r1 + r2 - distance (> 0 when touching). `relative_velocity` is the velocity of the
// second body relative to the first at the contact point. Forces are forces ON THE FIRST BODY;
// the second body gets the opposite (Newton's third law). All quantities SI.
//
// Law (FACTS.md, "contact model"):
//   normal:  Fn = kn * overlap (compressive positive), plus a viscous dashpot -cn * vn with
//            cn = 2 zeta_n sqrt(m* kn). Unbonded contacts carry no tension: they exist only while
//            overlap > 0.
//   shear:   incremental spring: Fs += ks * vt * dt, the history first turned into the current
//            tangent plane (magnitude kept) so it follows a rotating contact. Coulomb limit
//            |Fs| <= mu * Fn (sliding). A shear dashpot cs = 2 zeta_s sqrt(m* ks) acts while not
//            sliding.
//   bond:    a bonded contact also carries tension (Fn < 0) and never slides. Tension above the
//            tensile strength breaks it and zeroes both forces; |Fs| above the shear strength
//            breaks it and the contact goes on as linear frictional.
#pragma once

#include <cmath>
#include <cstdint>

#include "kernel/core/vec3.h"

namespace triaxcal::kernel {

// Stiffness, friction and damping of one kind of contact (particle-particle or particle-wall).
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
};

// Strength of contact bonds, N. Used only for contacts whose history says "bonded".
struct BondStrength {
  double tensile = 0.0;
  double shear = 0.0;
};

// Bond breaks, by mode.
struct BondBreaks {
  long tensile = 0;
  long shear = 0;
};

// What a contact remembers between steps. Survives neighbour-list rebuilds and reordering.
struct ContactHistory {
  // Shear force on the first body, N (the incremental spring's state).
  Vec3 shear_force;
  // 1 while a contact bond joins the two bodies.
  std::uint8_t bonded = 0;
  // 1 if the contact carried force in the last step (touching or bonded).
  std::uint8_t active = 0;
};

enum class ContactEvent : std::uint8_t { kNone, kBondBrokeInTension, kBondBrokeInShear };

struct ContactForce {
  // Total force on the first body, N.
  Vec3 force;
  // Tangential part of `force`, N (the part that makes torques).
  Vec3 tangential;
  // Spring normal force kn * overlap, N (compressive positive); for energies and tallies.
  double normal_spring = 0.0;
  ContactEvent event = ContactEvent::kNone;
};

// Evaluates one contact and updates its history. `inv_mass_sum` is 1/m1 + 1/m2 (1/m for a
// wall), the inverse of the effective mass the dashpots need. `dt` is the time step, s.
inline ContactForce LinearContact(const Vec3& normal, double overlap,
                                  const Vec3& relative_velocity, double inv_mass_sum,
                                  const LinearContactParams& params, const BondStrength& bond,
                                  double dt, ContactHistory* history) {
  ContactForce out;
  if (overlap <= 0.0 && !history->bonded) {
    history->shear_force = Vec3();
    history->active = 0;
    return out;
  }

  if (params.friction == 0.0 && params.normal_damping_ratio == 0.0 && !history->bonded) {
    // Frictionless and undamped (the paper's walls): the Coulomb limit mu Fn = 0 caps the shear
    // spring at zero in every step, and a shear dashpot acts only while not sliding, never; so
    // only the normal spring acts. The numbers the general path gives, without its arithmetic.
    out.normal_spring = params.normal_stiffness * overlap;
    out.force = normal * -out.normal_spring;
    history->shear_force = Vec3();
    history->active = 1;
    return out;
  }

  const double normal_speed = Dot(relative_velocity, normal);  // > 0: separating
  const Vec3 tangential_velocity = relative_velocity - normal * normal_speed;

  // Turn the stored shear force into the current tangent plane, keeping its magnitude.
  Vec3 shear = history->shear_force;
  const double off_plane = Dot(shear, normal);
  if (off_plane != 0.0) {
    // Projection shortens the force by the factor sqrt(1 - x), x = off_plane^2 / |Fs|^2 (the
    // squared sine of the normal's turn in one step, ~1e-10 in quasi-static shearing); undo it
    // to second order, 1 / sqrt(1 - x) = 1 + x / 2 + O(x^2), which saves a square root.
    const double x = off_plane * off_plane / SquaredNorm(shear);
    shear -= normal * off_plane;
    shear *= 1.0 + 0.5 * x;
  }
  shear += tangential_velocity * (params.shear_stiffness * dt);

  const double normal_spring = params.normal_stiffness * overlap;
  out.normal_spring = normal_spring;
  bool sliding = false;

  if (history->bonded) {
    if (-normal_spring > bond.tensile) {
      history->bonded = 0;
      history->active = 0;
      history->shear_force = Vec3();
      out.normal_spring = 0.0;
      out.event = ContactEvent::kBondBrokeInTension;
      return out;
    }
    if (SquaredNorm(shear) > bond.shear * bond.shear) {
      history->bonded = 0;
      out.event = ContactEvent::kBondBrokeInShear;
    }
  }
  if (!history->bonded) {
    if (overlap <= 0.0) {  // a shear break of a bond in tension leaves nothing in contact
      history->shear_force = Vec3();
      history->active = 0;
      out.normal_spring = 0.0;
      return out;
    }
    const double limit = params.friction * normal_spring;
    const double magnitude2 = SquaredNorm(shear);
    if (magnitude2 > limit * limit) {
      shear *= limit / std::sqrt(magnitude2);
      sliding = true;
    }
  }
  history->shear_force = shear;
  history->active = 1;

  double normal_total = normal_spring;
  Vec3 tangential = shear;
  const bool damped = params.normal_damping_ratio > 0.0 || params.shear_damping_ratio > 0.0;
  const double effective_mass = damped ? 1.0 / inv_mass_sum : 0.0;
  if (params.normal_damping_ratio > 0.0) {
    const double cn =
        2.0 * params.normal_damping_ratio * std::sqrt(effective_mass * params.normal_stiffness);
    normal_total -= cn * normal_speed;
  }
  if (params.shear_damping_ratio > 0.0 && !sliding) {
    const double cs =
        2.0 * params.shear_damping_ratio * std::sqrt(effective_mass * params.shear_stiffness);
    tangential += tangential_velocity * cs;
  }
  out.tangential = tangential;
  out.force = tangential - normal * normal_total;
  return out;
}

}  // namespace triaxcal::kernel
