// The preparation methods (SampleOptions::method) on a small sample: each gives the same bits
// with 1, 2 and 3 threads; compaction starts from a loose, non-overlapping cloud; distribute
// takes a nominal porosity below random close packing, as PFC's `ball distribute` does, and
// reports the porosity the packing actually consolidates to.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>

#include "kernel/measure/measurements.h"
#include "kernel/protocol/sample_methods.h"
#include "kernel/protocol/sample_preparation.h"
#include "tests/kernel/test_helpers.h"

using namespace triaxcal::kernel;
using namespace triaxcal::kernel::testing;

namespace {

SampleOptions SmallFixedFriction(PreparationMethod method) {
  SampleOptions s = SmallSampleOptions();
  s.method = method;
  s.auto_generation_friction = false;  // one preparation, no search
  s.generation_friction = 0.2;
  return s;
}

PreparedSample Prepare(const SampleOptions& sample, int threads) {
  EngineOptions engine;
  engine.threads = threads;
  const LinearContactParams contact = Model(6e4, 6e4 / 1.33, 0.5).linear;
  LinearContactParams wall = contact;
  wall.friction = 0.0;
  return PrepareSample(sample, engine, contact, wall, 100e3, ServoOptions(), PreparationStart(),
                       nullptr);
}

bool SameBits(const Packing& a, const Packing& b) {
  return a.positions.size() == b.positions.size() &&
         std::memcmp(a.positions.data(), b.positions.data(), a.positions.size() * sizeof(Vec3)) ==
             0 &&
         std::memcmp(&a.cylinder_radius, &b.cylinder_radius, sizeof(double)) == 0 &&
         std::memcmp(&a.top_z, &b.top_z, sizeof(double)) == 0;
}

}  // namespace

TEST_CASE("every preparation method gives the same bits with 1, 2 and 3 threads",
          "[kernel][protocol][determinism]") {
  for (const PreparationMethod method :
       {PreparationMethod::kRadiusExpansion, PreparationMethod::kCompaction,
        PreparationMethod::kDistribute}) {
    INFO(PreparationMethodName(method));
    SampleOptions sample = SmallFixedFriction(method);
    if (method == PreparationMethod::kDistribute) sample.porosity = 0.36;
    const PreparedSample one = Prepare(sample, 1);
    REQUIRE(one.status == PreparationStatus::kReady);
    CHECK(one.packing.method == PreparationMethodName(method));
    for (const int threads : {2, 3}) {
      const PreparedSample many = Prepare(sample, threads);
      REQUIRE(many.status == PreparationStatus::kReady);
      CHECK(SameBits(one.packing, many.packing));
    }
  }
}

TEST_CASE("compaction starts from a cloud at the cloud porosity with no sphere overlapping",
          "[kernel][protocol]") {
  SampleOptions sample = SmallFixedFriction(PreparationMethod::kCompaction);
  Engine engine(EngineOptions(), Model(6e4, 6e4 / 1.33, 0.2));
  PlaceLooseCloud(sample, Model(6e4, 6e4 / 1.33, 0.0).linear, &engine);
  engine.RefreshContactList();
  CHECK(SamplePorosity(engine) == Approx(sample.cloud_porosity).margin(0.005));
  const Particles& p = engine.particles();
  const ContactList& list = engine.contacts();
  for (std::size_t k = 0; k < list.size(); ++k) {
    const std::int32_t i = list.first[k], j = list.second[k];
    CHECK(Norm(p.position[j] - p.position[i]) >= p.radius[i] + p.radius[j]);
  }
  // Every sphere wholly inside the enlarged vessel.
  const double R = engine.cylinders()[0].radius, H = engine.planes()[1].point.z;
  for (std::size_t i = 0; i < p.size(); ++i) {
    CHECK(std::hypot(p.position[i].x, p.position[i].y) + p.radius[i] <= R);
    CHECK(p.position[i].z - p.radius[i] >= 0.0);
    CHECK(p.position[i].z + p.radius[i] <= H);
  }
}

TEST_CASE("distribute takes a nominal porosity below random close packing and reports the real one",
          "[kernel][protocol]") {
  // 0.32 is denser than any packing of rigid spheres of this size range (random close packing
  // is ~0.36): the spheres start with overlaps, and the consolidated packing is looser than the
  // nominal value but denser than a packing made without overlaps at the same friction.
  SampleOptions sample = SmallFixedFriction(PreparationMethod::kDistribute);
  sample.porosity = 0.32;
  const PreparedSample nominal_dense = Prepare(sample, 2);
  REQUIRE(nominal_dense.status == PreparationStatus::kReady);
  sample.porosity = 0.45;
  const PreparedSample nominal_loose = Prepare(sample, 2);
  REQUIRE(nominal_loose.status == PreparationStatus::kReady);
  CHECK(nominal_dense.packing.porosity > 0.32);
  CHECK(nominal_dense.packing.porosity < nominal_loose.packing.porosity);
  // No search: one attempt each, at the friction given.
  CHECK(nominal_dense.packing.generation_friction == 0.2);
}
