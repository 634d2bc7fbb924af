// The packing-structure measurements against answers known in closed form: the volume of a
// sphere inside a coaxial cylinder, the coordination of a chain with a rattler, the fabric of
// contacts along one axis.
#include "kernel/measure/packing_structure.h"

#include <catch2/catch.hpp>
#include <cmath>

#include "kernel/core/constants.h"
#include "tests/kernel/test_helpers.h"

using namespace triaxcal::kernel;
using namespace triaxcal::kernel::testing;

namespace {

// An engine with the sample's walls (lateral radius R, platens at 0 and H, m) and no particles.
std::unique_ptr<Engine> EmptySample(double R, double H) {
  auto engine = std::make_unique<Engine>(UndampedOptions(1e-9), Model(1e4, 1e4, 0.5));
  AddSampleWalls(R, 0.0, H, Model(1e4, 1e4, 0.0).linear, engine.get());
  return engine;
}

// Solid volume of a sphere of radius r centred on the axis inside the cylinder of radius rho:
// 4/3 pi (r^3 - (r^2 - rho^2)^(3/2)) for rho < r.
double SphereInsideCylinder(double r, double rho) {
  if (rho >= r) return 4.0 / 3.0 * kPi * r * r * r;
  return 4.0 / 3.0 * kPi * (r * r * r - std::pow(r * r - rho * rho, 1.5));
}

}  // namespace

TEST_CASE("radial porosity shells hold a sphere's volume as the analytic cylinder cut",
          "[kernel][packing_structure]") {
  const double R = 5e-3, H = 40e-3, r = 2e-3;
  auto engine = EmptySample(R, H);
  engine->AddParticle(Vec3(0, 0, 0.5 * H), r, kDensity);
  engine->RefreshContactList();
  PackingStructureOptions options;
  options.quadrature_side = 60;
  const PackingStructure s = MeasurePackingStructure(*engine, options);
  REQUIRE(s.radial_profile.size() == 10);  // 0.5 mm shells from the wall to the axis
  const double band = 0.6 * H;
  double solid_total = 0.0;
  for (const PorosityShell& shell : s.radial_profile) {
    const double outer = R - shell.distance_from_wall_min;
    const double inner = R - shell.distance_from_wall_max;
    const double volume = kPi * (outer * outer - inner * inner) * band;
    const double solid = (1.0 - shell.porosity) * volume;
    solid_total += solid;
    const double expected = SphereInsideCylinder(r, outer) - SphereInsideCylinder(r, inner);
    INFO("shell from " << inner << " to " << outer << " m");
    // Grid quadrature of 60 points across: within 1 % of the sphere's volume in every shell.
    CHECK(std::fabs(solid - expected) <= 0.01 * 4.0 / 3.0 * kPi * r * r * r);
  }
  // Every quadrature point carries an equal share of the exact volume: nothing is lost.
  CHECK(solid_total == Approx(4.0 / 3.0 * kPi * r * r * r).epsilon(1e-12));
  // The core (farther than 4 mean diameters = 16 mm from every wall) holds nothing here: the
  // sphere's radius is 2 mm but the core radius is 5 - 16 < 0.
  CHECK(std::isnan(s.porosity_core));
}

TEST_CASE("coordination counts contacts, and Thornton's number leaves the rattlers out",
          "[kernel][packing_structure]") {
  const double r = 1e-3;
  auto engine = EmptySample(20e-3, 40e-3);
  // A vertical chain of three spheres, each pair overlapping by 1e-6 m, and one loose sphere.
  for (int k = 0; k < 3; ++k) {
    engine->AddParticle(Vec3(0, 0, 10e-3 + k * (2.0 * r - 1e-6)), r, kDensity);
  }
  engine->AddParticle(Vec3(10e-3, 0, 20e-3), r, kDensity);
  engine->Step();
  const PackingStructure s = MeasurePackingStructure(*engine);
  CHECK(s.contacts == 2);
  CHECK(s.coordination_whole_sample == Approx(2.0 * 2 / 4));
  // N0 = 1 (the loose sphere), N1 = 2 (the chain's ends): (2 x 2 - 2) / (4 - 1 - 2) = 2.
  CHECK(s.rattlers == 3);
  CHECK(s.coordination_without_rattlers == Approx(2.0));
  // Both contacts point along z: phi_zz = 1, the axial deviator 1 - (0 + 0) / 2.
  CHECK(s.fabric[8] == Approx(1.0));
  CHECK(s.fabric_deviator_axial == Approx(1.0));
}

TEST_CASE("the fabric deviator is negative for horizontal contacts and zero for a cubic star",
          "[kernel][packing_structure]") {
  const double r = 1e-3, gap = 2.0 * r - 1e-6;
  SECTION("a horizontal chain along x") {
    auto engine = EmptySample(20e-3, 40e-3);
    for (int k = 0; k < 3; ++k) engine->AddParticle(Vec3(k * gap, 0, 20e-3), r, kDensity);
    engine->Step();
    const PackingStructure s = MeasurePackingStructure(*engine);
    CHECK(s.fabric[0] == Approx(1.0));
    CHECK(s.fabric_deviator_axial == Approx(-0.5));
  }
  SECTION("one contact along each axis") {
    auto engine = EmptySample(20e-3, 40e-3);
    const Vec3 c(0, 0, 20e-3);
    engine->AddParticle(c, r, kDensity);
    engine->AddParticle(c + Vec3(gap, 0, 0), r, kDensity);
    engine->AddParticle(c + Vec3(0, gap, 0), r, kDensity);
    engine->AddParticle(c + Vec3(0, 0, gap), r, kDensity);
    engine->Step();
    const PackingStructure s = MeasurePackingStructure(*engine);
    REQUIRE(s.contacts == 3);
    for (int a = 0; a < 3; ++a) CHECK(s.fabric[4 * a] == Approx(1.0 / 3.0));
    CHECK(std::fabs(s.fabric_deviator_axial) < 1e-12);
  }
}
