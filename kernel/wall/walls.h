// Rigid walls: planes (the platens) and a vertical cylinder (the lateral membrane). Each wall has
// its own contact stiffness and friction, a prescribed velocity, and after every step reports what
// the particles do to it: the servo (kernel/wall/servo.h) and the stress measurements read that.
#pragma once

#include <cmath>
#include <string>

#include "kernel/contact/linear_contact.h"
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

// Where a particle meets a wall.
struct WallContactGeometry {
  Vec3 normal;            // unit vector from the particle centre towards the wall
  double overlap = 0.0;   // radius - distance to the wall surface, m (> 0 touching)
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
    WallContactGeometry g;
    const double distance = Distance(p);
    g.normal = -normal;
    g.overlap = radius - distance;
    g.surface_velocity = velocity;
    g.in_reach = true;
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
    WallContactGeometry g;
    const double dx = p.x - center_x, dy = p.y - center_y;
    const double rho = std::sqrt(dx * dx + dy * dy);
    // On the axis every direction is radial; pick x so the geometry stays defined.
    g.normal = rho > 0.0 ? Vec3(dx / rho, dy / rho, 0.0) : Vec3(1, 0, 0);
    g.overlap = particle_radius - (radius - rho);
    g.surface_velocity = g.normal * radial_velocity;
    g.in_reach = true;
    return g;
  }
  void Move(double dt) { radius += radial_velocity * dt; }
};

}  // namespace triaxcal::kernel
