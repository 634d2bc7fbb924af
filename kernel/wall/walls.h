// Rigid walls: planes (the platens) and a vertical cylinder (the lateral membrane). Each wall has
// its own contact stiffness and friction, a prescribed velocity, and after every step reports what
// the particles do to it: the servo (kernel/wall/servo.h) and the stress measurements read that.
// Where a particle meets a wall is the contact geometry of kernel/contact/contact_geometry.h;
// wall_set.h numbers the walls and dispatches on their kind.
#pragma once

#include <cmath>
#include <string>

#include "kernel/contact/contact_geometry.h"
#include "kernel/contact/contact_law.h"
#include "kernel/core/vec3.h"

namespace triaxcal::kernel {

// What the particles did to a wall in the last step.
struct WallTally {
  // Total force exerted by the particles on the wall, N.
  Vec3 force;
  // Sum of the normal contact forces on the wall (compressive positive), N.
  double normal_force = 0.0;
  // Number of particles touching the wall.
  int contacts = 0;
  // Summed normal stiffness of those contacts, N/m (eq. 1's Kn_w * Nc).
  double stiffness = 0.0;
};

// Where a particle meets a wall: the contact's geometry (the particle first, the wall second:
// the normal points from the particle towards the wall, arm_second is 0) and how the wall's
// surface moves there.
struct WallContactGeometry : ContactGeometry {
  Vec3 surface_velocity;  // velocity of the wall surface at the contact point, m/s
  bool in_reach = false;  // false when a finite plane's edge is passed
};

// An infinite or square plane. Particles live on the side `normal` points to.
struct PlaneWall {
  Vec3 point;              // a point on the plane, m
  Vec3 normal{0, 0, 1};    // unit normal pointing into the particles
  Vec3 velocity;           // translation velocity, m/s
  double half_size = 0.0;  // half the side of the square around `point`, m; 0 = infinite
  LinearContactParams contact;
  WallTally tally;
  std::string name;
  // In-plane axes of the square (from the normal; see SetNormal), unit vectors.
  Vec3 axis1{1, 0, 0}, axis2{0, 1, 0};

  // Sets the unit normal and the square's in-plane axes: the two axes most nearly perpendicular
  // to the normal.
  void SetNormal(const Vec3& n) {
    normal = n / Norm(n);
    const Vec3 u = std::fabs(normal.x) < 0.9 ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
    axis1 = Cross(normal, u) / Norm(Cross(normal, u));
    axis2 = Cross(normal, axis1);
  }

  // Signed distance from a point to the plane, m (positive on the particle side).
  double Distance(const Vec3& p) const { return Dot(p - point, normal); }

  WallContactGeometry Probe(const Vec3& p, double radius) const {
    WallContactGeometry g{SpherePlaneGeometry(p, radius, point, normal), velocity, true};
    if (half_size > 0.0) {  // a square of side 2 half_size around `point`
      const Vec3 offset = p - point;
      g.in_reach = std::fabs(Dot(offset, axis1)) <= half_size &&
                   std::fabs(Dot(offset, axis2)) <= half_size;
    }
    return g;
  }
  // Advances the wall by one step.
  void Move(double dt) { point += velocity * dt; }
};

// A vertical cylinder (axis parallel to z) holding the particles inside it.
struct CylinderWall {
  double center_x = 0.0, center_y = 0.0;  // axis position, m
  double radius = 0.0;                    // m
  double radial_velocity = 0.0;           // dR/dt, m/s
  LinearContactParams contact;
  WallTally tally;
  std::string name;

  WallContactGeometry Probe(const Vec3& p, double particle_radius) const {
    const ContactGeometry g =
        SphereCylinderGeometry(p, particle_radius, center_x, center_y, radius);
    return {g, g.normal * radial_velocity, true};
  }
  void Move(double dt) { radius += radial_velocity * dt; }
};

}  // namespace triaxcal::kernel
