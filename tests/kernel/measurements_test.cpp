// Measurements against hand-computable configurations.
#include <catch2/catch.hpp>
#include <cmath>

#include "kernel/core/constants.h"
#include "kernel/measure/measurements.h"
#include "tests/kernel/test_helpers.h"

using namespace triaxcal::kernel;
using namespace triaxcal::kernel::testing;

TEST_CASE("sphere intersection volume: disjoint, contained and half-lens cases",
          "[kernel][measure]") {
  const double r = 1e-3;
  const double sphere = 4.0 / 3.0 * kPi * r * r * r;
  CHECK(SphereIntersectionVolume(r, r, 2.5 * r) == 0.0);
  CHECK(SphereIntersectionVolume(10 * r, r, 2 * r) == Approx(sphere).epsilon(1e-14));
  // Two equal spheres through each other's centres: lens volume 5/12 pi r^3 (closed form).
  CHECK(SphereIntersectionVolume(r, r, r) == Approx(5.0 / 12.0 * kPi * r * r * r).epsilon(1e-12));
  // A small sphere centred on a big sphere's surface: nearly half inside (exactly half as the
  // big radius grows; 1e-3 here from the curvature of the big surface).
  CHECK(SphereIntersectionVolume(1.0, r, 1.0) == Approx(0.5 * sphere).epsilon(1e-3));
}

TEST_CASE("porosity, coordination and contacts of a touching chain", "[kernel][measure]") {
  EngineOptions options;
  options.reorder_particles = false;
  options.threads = 1;
  Engine engine(options, Model(6e4, 4.5e4, 0.5));
  // Five spheres in a row, each overlapping the next by 1 um: 4 contacts.
  const double r = 1e-3, overlap = 1e-6;
  for (int k = 0; k < 5; ++k) engine.AddParticle(Vec3(k * (2 * r - overlap), 0, 0), r, kDensity);
  engine.SetTimeStep(1e-9);
  engine.Step();
  CHECK(ActiveContactCount(engine) == 4);
  CHECK(ContactsPerParticle(engine) == Approx(2.0 * 4 / 5));
  // A sphere of radius 2.5 r around the middle ball holds 3 centres (k = 1, 2, 3, at 0 and
  // +-2 r) and the 2 contact points between them (at +-r; the next ones are at +-3 r, outside):
  // Cn = 2 Nc / Nb = 4 / 3.
  const Vec3 middle = engine.particles().position[2];
  const Coordination c = CoordinationInSphere(engine, middle, 2.5 * r);
  CHECK(c.balls == 3);
  CHECK(c.contacts == 2);
  CHECK(c.number == Approx(2.0 * 2 / 3));
  // A big sphere holding every ball entirely: porosity 1 - 5 V_ball / V_region (overlaps of
  // 1 um counted twice: a relative error ~1e-6 in the solid volume).
  const double big = 20 * r;
  const double expected = 1.0 - 5 * std::pow(r, 3) / std::pow(big, 3);
  CHECK(PorosityInSphere(engine, middle, big) == Approx(expected).epsilon(1e-9));
  // At rest and unloaded except for the tiny overlaps: every contact carries kn x overlap; the
  // three inner balls are pushed equally from both sides, the two end balls outwards by one
  // contact's force, so the mean net force is 2 / 5 of a contact's: ratio 0.4.
  CHECK(MeanContactForce(engine) == Approx(6e4 * overlap).epsilon(1e-6));
  CHECK(UnbalancedForceRatio(engine) == Approx(0.4).epsilon(1e-6));
}

TEST_CASE("largest bond loads: the pull on a stretched bond, none from a compressed one",
          "[kernel][measure][bond]") {
  EngineOptions options;
  options.reorder_particles = false;
  options.threads = 1;
  ContactModel model = Model(6e4, 4.5e4, 0.5);
  model.bond.tensile = 5.0;
  model.bond.shear = 5.0;
  Engine engine(options, model);
  // Three spheres in a row: the first pair overlaps by 1 um (compressed), the second is 3 um
  // apart (bonded across the gap, so its spring pulls with kn x 3 um = 0.18 N).
  const double r = 1e-3;
  engine.AddParticle(Vec3(0, 0, 0), r, kDensity);
  engine.AddParticle(Vec3(2 * r - 1e-6, 0, 0), r, kDensity);
  engine.AddParticle(Vec3(4 * r + 2e-6, 0, 0), r, kDensity);
  engine.SetTimeStep(1e-9);
  engine.Step();
  REQUIRE(engine.InstallBonds(5e-6) == 2);
  CHECK(LargestBondLoads(engine).intact == 2);
  engine.Step();
  const BondLoads loads = LargestBondLoads(engine);
  CHECK(loads.intact == 2);
  CHECK(loads.max_tension == Approx(6e4 * 3e-6).epsilon(1e-4));
  CHECK(loads.max_shear == Approx(0.0).margin(1e-12));  // the pairs are collinear
  CHECK(loads.max_tension < model.bond.tensile);
}
