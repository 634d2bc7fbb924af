// The engine's walls under one numbering: planes first, then cylinders (wall histories, wall
// masks and tallies are indexed by it). The one place that asks which kind a wall is.
#pragma once

#include <vector>

#include "kernel/contact/contact_law.h"
#include "kernel/core/vec3.h"
#include "kernel/wall/walls.h"

namespace triaxcal::kernel {

struct WallSet {
  std::vector<PlaneWall> planes;
  std::vector<CylinderWall> cylinders;

  int count() const { return static_cast<int>(planes.size() + cylinders.size()); }
  bool is_plane(int wall) const { return wall < static_cast<int>(planes.size()); }

  // Where a sphere (centre, radius, m) meets wall `wall`.
  WallContactGeometry Probe(int wall, const Vec3& centre, double radius) const {
    return is_plane(wall) ? planes[wall].Probe(centre, radius)
                          : cylinders[wall - planes.size()].Probe(centre, radius);
  }
  const LinearContactParams& contact(int wall) const {
    return is_plane(wall) ? planes[wall].contact : cylinders[wall - planes.size()].contact;
  }
  const WallTally& tally(int wall) const {
    return is_plane(wall) ? planes[wall].tally : cylinders[wall - planes.size()].tally;
  }
  WallTally& tally(int wall) {
    return is_plane(wall) ? planes[wall].tally : cylinders[wall - planes.size()].tally;
  }
  // The coordinate whose change since the last rebuild the skin test bounds, m: a plane's
  // offset along its normal, a cylinder's radius.
  double Position(int wall) const {
    return is_plane(wall) ? Dot(planes[wall].point, planes[wall].normal)
                          : cylinders[wall - planes.size()].radius;
  }
  // Advances every wall by one step, s.
  void Move(double dt) {
    for (PlaneWall& wall : planes) wall.Move(dt);
    for (CylinderWall& wall : cylinders) wall.Move(dt);
  }
};

}  // namespace triaxcal::kernel
