// The Love-Weber average stress (kernel/measure/average_stress.h) on a lattice in a box, where
// equilibrium is exact and the sum can be done by hand.
#include "kernel/measure/average_stress.h"

#include <catch2/catch.hpp>
#include <cmath>

#include "tests/kernel/test_helpers.h"

using namespace triaxcal::kernel;
using namespace triaxcal::kernel::testing;

namespace {

constexpr double kRadius = 1e-3;  // m
constexpr double kKn = 6e4;       // N/m

PlaneWall Wall(const Vec3& point, const Vec3& normal) {
  PlaneWall wall;
  wall.point = point;
  wall.normal = normal;
  wall.contact.normal_stiffness = kKn;
  wall.contact.shear_stiffness = kKn / 1.33;
  wall.name = "box";
  return wall;
}

}  // namespace

TEST_CASE("the average stress of a compressed cubic lattice in a box is the hand sum",
          "[kernel][measure]") {
  // n^3 equal spheres on a simple cubic lattice, every contact (pairs and the six walls)
  // overlapping by delta: equal and opposite normal forces kn delta, no net force on any sphere.
  // Along x, n^2 (n - 1) pairs have branches 2 r - delta and 2 n^2 wall contacts half-branches
  // r - delta / 2, so sigma_xx = n^3 kn delta (2 r - delta) / L^3 over the box of side
  // L = n (2 r - delta) - delta; the walls' own stress, n^2 kn delta / L^2, is lower by the
  // half-overlap each wall contact reaches past the box: by delta / L.
  const int n = 3;
  const double delta = 2e-6;
  const double pitch = 2.0 * kRadius - delta;
  const double low = -(kRadius - delta), high = (n - 1) * pitch + kRadius - delta;
  const double side = high - low;
  Engine engine(UndampedOptions(1e-9), Model(kKn, kKn / 1.33, 0.5));
  for (int axis = 0; axis < 3; ++axis) {
    Vec3 normal;
    (axis == 0 ? normal.x : axis == 1 ? normal.y : normal.z) = 1.0;
    engine.AddPlane(Wall(normal * low, normal));
    engine.AddPlane(Wall(normal * high, -normal));
  }
  for (int x = 0; x < n; ++x) {
    for (int y = 0; y < n; ++y) {
      for (int z = 0; z < n; ++z) engine.AddParticle(Vec3(x, y, z) * pitch, kRadius, kDensity);
    }
  }
  engine.Run(1);  // one force pass; the spheres do not move (no net force)
  const Eigen::Matrix3d sigma = AverageStress(engine, side * side * side);
  const double expected = n * n * n * kKn * delta * pitch / (side * side * side);
  // Round-off only: sums of a few hundred terms of similar size.
  constexpr double kRoundOff = 1e-9;
  for (int i = 0; i < 3; ++i) {
    INFO("axis " << i);
    CHECK(sigma(i, i) == Approx(expected).epsilon(kRoundOff));
    for (int j = 0; j < 3; ++j) {
      if (j != i) CHECK(std::fabs(sigma(i, j)) < kRoundOff * expected);
    }
    const double wall_stress = engine.planes()[2 * i].tally.normal_force / (side * side);
    CHECK(sigma(i, i) / wall_stress == Approx(1.0 + delta / side).epsilon(kRoundOff));
  }
  // Twice the volume, half the stress: V is the caller's.
  CHECK(AverageStress(engine, 2.0 * side * side * side)(0, 0) == Approx(0.5 * expected));
}
