// A simple cubic lattice of equal spheres between two planes under small uniaxial strain has the
// modulus E = kn / (2R): each column is a chain of springs kn, one per 2R of height.
#include <catch2/catch.hpp>

#include "tests/kernel/test_helpers.h"

using namespace triaxcal::kernel;
using namespace triaxcal::kernel::testing;

TEST_CASE("simple cubic lattice: stress / strain = kn / (2R)", "[kernel][physics][lattice]") {
  const double radius = 1e-3, kn = 6e4;
  const int nx = 4, nz = 6;
  EngineOptions options;
  options.threads = 1;
  Engine engine(options, Model(kn, kn / 1.33, 0.5));
  // Wall springs of 2 kn act as half of a particle-particle spring each, so a column of nz
  // spheres is exactly nz springs kn in series over a height 2 R nz.
  PlaneWall bottom, top;
  bottom.contact.normal_stiffness = top.contact.normal_stiffness = 2 * kn;
  bottom.contact.shear_stiffness = top.contact.shear_stiffness = kn;
  bottom.contact.friction = top.contact.friction = 0.0;
  top.point = Vec3(0, 0, 2 * radius * nz);
  top.normal = Vec3(0, 0, -1);
  bottom.name = "bottom";
  top.name = "top";
  engine.AddPlane(bottom);
  engine.AddPlane(top);
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < nx; ++j)
      for (int k = 0; k < nz; ++k) {
        engine.AddParticle(Vec3(2 * radius * i, 2 * radius * j, radius + 2 * radius * k), radius,
                           kDensity);
      }
  const double strain = 1e-4;
  const double height = 2 * radius * nz;
  engine.planes()[1].point.z = height * (1 - strain);
  engine.Run(30000);  // local damping settles the columns
  const double area = nx * nx * 4 * radius * radius;  // each column carries a (2R)^2 cell
  const double stress = engine.planes()[1].tally.normal_force / area;
  // Linear springs and exact geometry: the answer is exact up to the residual oscillation and
  // the second-order change of the cell area, far below the 1 % tolerance asked for.
  CHECK(stress / strain == Approx(kn / (2 * radius)).epsilon(0.01));
  CHECK(engine.planes()[0].tally.normal_force ==
        Approx(engine.planes()[1].tally.normal_force).epsilon(1e-6));
  CHECK(engine.planes()[1].tally.contacts == nx * nx);
}
