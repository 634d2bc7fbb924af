// The time-step stability limit (kernel/measure/stability.h) against the analytic single-particle
// frequencies, and its use as a check in the triaxial protocol.
#include "kernel/measure/stability.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "tests/kernel/test_helpers.h"

using namespace triaxcal::kernel;
using namespace triaxcal::kernel::testing;

namespace {

constexpr double kRadius = 1e-3;  // m

// A sphere resting on a floor: one wall contact with normal -z (from the sphere towards the wall).
Engine RestingSphere(double kn, double ks) {
  EngineOptions options;
  options.gravity = Vec3(0, 0, -9.81);
  options.threads = 1;
  Engine engine(options, Model(kn, ks, 0.5));
  PlaneWall floor;
  floor.contact.normal_stiffness = kn;
  floor.contact.shear_stiffness = ks;
  floor.name = "floor";
  engine.AddPlane(floor);
  engine.AddParticle(Vec3(0, 0, kRadius - 1e-6), kRadius, kDensity);
  engine.Run(10);
  return engine;
}

}  // namespace

TEST_CASE("stability limit of one contact: 2 sqrt(m / k) and 2 sqrt(I / (ks a^2))",
          "[kernel][stability]") {
  const double mass = SphereMass(kRadius), inertia = 0.4 * mass * kRadius * kRadius;
  SECTION("kn = ks: rotation is the faster mode (I / a^2 = 0.4 m < m)") {
    const Engine engine = RestingSphere(6e4, 6e4);
    const double arm = kRadius - 0.5 * (kRadius - engine.particles().position[0].z);
    const StepStability s = StabilityLimit(engine);
    // One contact: K_t has eigenvalues kn, ks, ks; K_r has ks a^2 twice and 0. Exact but for
    // the eigen-solver's round-off.
    CHECK(s.limit_s == Approx(2.0 * std::sqrt(inertia / (6e4 * arm * arm))).epsilon(1e-9));
    CHECK(s.rotational);
    CHECK(s.contacts == 1);
    CHECK(s.particle_id == 0);
  }
  SECTION("kn = 10 ks: translation along the normal is the faster mode") {
    const Engine engine = RestingSphere(6e5, 6e4);
    const StepStability s = StabilityLimit(engine);
    CHECK(s.limit_s == Approx(2.0 * std::sqrt(mass / 6e5)).epsilon(1e-9));
    CHECK_FALSE(s.rotational);
  }
  SECTION("no contacts: no limit") {
    EngineOptions options;
    options.threads = 1;
    Engine engine(options, Model(6e4, 6e4, 0.5));
    engine.AddParticle(Vec3(0, 0, 0), kRadius, kDensity);
    engine.Run(1);
    CHECK(StabilityLimit(engine).limit_s == std::numeric_limits<double>::infinity());
    CHECK(UnstableStepMessage(engine, "testing").empty());
  }
}
