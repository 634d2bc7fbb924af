// Where a contact is and how its two surfaces move there: the geometry every contact law starts
// from, for the three pairs of shapes the kernel has (sphere-sphere, sphere-plane,
// sphere-cylinder), and the one test of whether two bodies touch.
//
// Conventions, for all contact code. A contact joins a "first" body (a particle) and a "second"
// body (a particle or a wall). `normal` is the unit vector from the first body's centre towards
// the second body. `overlap` is r1 + r2 - distance for two spheres and radius - distance to the
// surface for a wall; the bodies touch while it is positive (Touching). The contact point lies on
// the normal in the middle of the overlap, `arm_first` from the first centre and `arm_second`
// from the second (0 for a wall); the branch vectors from the centres to it are
// normal * arm_first and -normal * arm_second. All quantities SI.
//
// Every function here is plain arithmetic on doubles without branches (a select at most), so
// that the SIMD force pass runs the same functions lane by lane as the scalar code runs them
// once (undamped_pair_kernel.cpp): one formula, the same bits on every path.
#pragma once

#include <cmath>

#include "kernel/core/vec3.h"

namespace triaxcal::kernel {

struct ContactGeometry {
  Vec3 normal;              // unit, from the first body towards the second
  double overlap = 0.0;     // m, > 0 while touching
  double arm_first = 0.0;   // centre of the first body to the contact point, m
  double arm_second = 0.0;  // centre of the second body to the contact point, m (0: a wall)

  Vec3 ContactPoint(const Vec3& first_centre) const { return first_centre + normal * arm_first; }
  Vec3 BranchFirst() const { return normal * arm_first; }
  Vec3 BranchSecond() const { return normal * -arm_second; }
};

// The touching test, the only one in the kernel: the force pass, its flags, the wall contacts,
// the measurements and the reference loop all ask this of the same overlap.
inline bool Touching(double overlap) { return overlap > 0.0; }

// Distance between two centres, m, and its inverse, from d = x2 - x1: the square root and the
// division of a sphere-sphere contact, apart from the rest of its geometry so that the SIMD pass
// can run them in a loop of their own.
struct CentreDistance {
  double distance = 0.0;
  double inverse = 0.0;
};

inline CentreDistance CentreDistanceOf(const Vec3& d) {
  const double distance = std::sqrt(SquaredNorm(d));
  return {distance, 1.0 / distance};
}

// Sphere-sphere geometry from d = x2 - x1, the radii r1 and r2 (m) and their centre distance.
inline ContactGeometry SphereSphereGeometry(const Vec3& d, double r1, double r2,
                                            const CentreDistance& c) {
  ContactGeometry g;
  g.normal = d * c.inverse;  // one division, not three
  g.overlap = (r1 + r2) - c.distance;
  g.arm_first = r1 - 0.5 * g.overlap;
  g.arm_second = r2 - 0.5 * g.overlap;
  return g;
}

// A cheap test that needs no square root: true only for pairs that cannot touch, that is whose
// overlap (reach - sqrt(dist2), reach = r1 + r2) is <= 0; false for every pair that touches and
// for a few that do not. Exact because sqrt rounds correctly and monotonically: dist2 above
// reach^2 gives sqrt(dist2) >= reach, and the factor 1 + 1e-12 (above 1 + 4 units of rounding)
// covers the rounding of reach * reach and of the product. Loops use it to skip listed pairs that
// stand apart before they compute the geometry; the touching test stays Touching().
inline bool CertainlyApart(double dist2, double reach) {
  return dist2 > reach * reach * (1.0 + 1e-12);
}

// Sphere-plane geometry: a sphere of `radius` centred at `centre` against a plane through
// `point` whose unit normal `plane_normal` points into the particles' side.
inline ContactGeometry SpherePlaneGeometry(const Vec3& centre, double radius, const Vec3& point,
                                           const Vec3& plane_normal) {
  ContactGeometry g;
  g.normal = -plane_normal;
  g.overlap = radius - Dot(centre - point, plane_normal);
  g.arm_first = radius - 0.5 * g.overlap;
  return g;
}

// Sphere-cylinder geometry: a sphere inside a cylinder of radius `cylinder_radius` whose axis is
// parallel to z through (axis_x, axis_y).
inline ContactGeometry SphereCylinderGeometry(const Vec3& centre, double radius, double axis_x,
                                              double axis_y, double cylinder_radius) {
  ContactGeometry g;
  const double dx = centre.x - axis_x, dy = centre.y - axis_y;
  const double rho = std::sqrt(dx * dx + dy * dy);
  // On the axis every direction is radial; pick x so the geometry stays defined.
  g.normal = rho > 0.0 ? Vec3(dx / rho, dy / rho, 0.0) : Vec3(1, 0, 0);
  g.overlap = radius - (cylinder_radius - rho);
  g.arm_first = radius - 0.5 * g.overlap;
  return g;
}

// How the two bodies move: what a contact law needs of their velocities.
struct BodyMotion {
  Vec3 velocity_difference;  // v2 - v1, m/s; a wall: its surface's velocity minus the particle's
  Vec3 spin_first;           // w1, rad/s
  Vec3 spin_second;          // w2, rad/s; a wall: 0
};

// Velocity of the second body's surface relative to the first's at the contact point, m/s:
// (v2 + w2 x b2) - (v1 + w1 x b1) with the branch vectors above; dv = v2 - v1. (The SIMD pass
// takes the three vectors apart: GCC 12 does not vectorize its loop with a BodyMotion in it.)
inline Vec3 RelativeVelocity(const Vec3& dv, const Vec3& w1, const Vec3& w2,
                             const ContactGeometry& g) {
  return dv - Cross(w1 * g.arm_first + w2 * g.arm_second, g.normal);
}
inline Vec3 RelativeVelocity(const BodyMotion& m, const ContactGeometry& g) {
  return RelativeVelocity(m.velocity_difference, m.spin_first, m.spin_second, g);
}

// The part of a relative velocity in the tangent plane of unit normal `normal`, m/s (its normal
// part is Dot(v, normal), > 0 separating).
inline Vec3 TangentialPart(const Vec3& v, const Vec3& normal) {
  return v - normal * Dot(v, normal);
}

// The angle the pair turns about its normal in one step, rad: the mean of the two spins' normal
// components, 0.5 (w1 + w2).n, times dt (`half_dt` = dt / 2). A wall does not turn (w2 = 0).
// The tangential models turn their history by it (tangential_models.h).
inline double TwistAngle(const Vec3& w1, const Vec3& w2, const Vec3& normal, double half_dt) {
  return Dot(w1 + w2, normal) * half_dt;
}
inline double TwistAngle(const BodyMotion& m, const Vec3& normal, double half_dt) {
  return TwistAngle(m.spin_first, m.spin_second, normal, half_dt);
}

}  // namespace triaxcal::kernel
