// The density a packing is prepared for is held whatever the contacts: the preparation uses the
// model's stiffness and ends consolidated with the model's friction, from one compaction start
// shared by every attempt (kernel/protocol/sample_preparation.h); porosities subtract the
// spheres' overlaps; a rebuilt packing keeps its shear springs.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <map>
#include <utility>

#include "kernel/measure/measurements.h"
#include "kernel/protocol/sample_preparation.h"
#include "tests/kernel/test_helpers.h"

using namespace triaxcal::kernel;
using namespace triaxcal::kernel::testing;

namespace {

// The small sample compacted from a cloud, its density searched (about 1,000 spheres: its
// porosity scatters by ~0.002 between nearby frictions, hence the tolerance).
SampleOptions SearchedSmallSample(double porosity) {
  SampleOptions s = SmallSampleOptions();
  s.method = PreparationMethod::kCompaction;
  s.auto_generation_friction = true;
  s.porosity = porosity;
  s.porosity_tolerance = 0.003;
  return s;
}

PreparedSample PrepareWith(const SampleOptions& sample, double kn, double friction,
                           const PreparationStart& start = PreparationStart()) {
  EngineOptions engine;
  engine.threads = 2;
  const LinearContactParams contact = Model(kn, kn / 1.33, friction).linear;
  LinearContactParams wall = contact;
  wall.friction = 0.0;
  return PrepareSample(sample, engine, contact, wall, 100e3, ServoOptions(), start, nullptr);
}

// The sample's compaction start, made once at the approach contacts, as every attempt and
// every candidate of a calibration shares it.
PreparationStart SharedStart(const SampleOptions& sample, Packing* start_packing = nullptr) {
  const PreparedSample start = MakeCompactionStart(
      sample, EngineOptions(), Model(6e4, 6e4 / 1.33, 0).linear, 100e3, ServoOptions(), nullptr);
  REQUIRE(start.status == PreparationStatus::kReady);
  if (start_packing != nullptr) *start_packing = start.packing;
  PreparationStart shared;
  shared.compaction_start = std::make_shared<const Packing>(start.packing);
  return shared;
}

}  // namespace

TEST_CASE("a packing prepared with soft or stiff contacts is held to its porosity",
          "[protocol][preparation]") {
  const SampleOptions sample = SearchedSmallSample(0.42);
  Packing start;
  const PreparationStart shared = SharedStart(sample, &start);
  // The start stands about kStartPorosityOffset above the target: not yet jammed.
  CHECK(start.porosity > sample.porosity + 0.5 * kStartPorosityOffset);
  const PreparedSample soft = PrepareWith(sample, 2e4, 0.5, shared);
  const PreparedSample stiff = PrepareWith(sample, 2e5, 0.5, shared);
  REQUIRE(soft.status == PreparationStatus::kReady);
  REQUIRE(stiff.status == PreparationStatus::kReady);
  // Ten times stiffer contacts overlap a tenth as much under 100 kPa: the same friction would
  // jam them ~0.02 looser (kernel/protocol/sample_preparation.cpp), so the search prepares the
  // soft packing with more friction to reach the same porosity.
  CHECK(std::fabs(soft.packing.porosity - sample.porosity) <= sample.porosity_tolerance);
  CHECK(std::fabs(stiff.packing.porosity - sample.porosity) <= sample.porosity_tolerance);
  CHECK(soft.packing.generation_friction > stiff.packing.generation_friction + 0.02);
  // Made from the shared start, not from a cloud of their own.
  CHECK(soft.packing.porosity_generated == start.porosity);
  CHECK(stiff.packing.porosity_generated == start.porosity);
}

TEST_CASE(
    "a search started from an earlier preparation remakes its packing or moves with the model",
    "[protocol][preparation]") {
  const SampleOptions sample = SearchedSmallSample(0.42);
  const PreparationStart shared = SharedStart(sample);
  const PreparedSample first = PrepareWith(sample, 6e4, 0.5, shared);
  REQUIRE(first.status == PreparationStatus::kReady);
  PreparationStart from_first = shared;
  from_first.earlier =
      EarlierPreparation{Model(6e4, 6e4 / 1.33, 0.5).linear, first.packing.generation_friction,
                         first.packing.porosity};
  // The same contacts start from the friction the earlier search ended with: one attempt, and
  // the very packing (same start, same contacts, same friction, a deterministic kernel).
  const PreparedSample again = PrepareWith(sample, 6e4, 0.5, from_first);
  REQUIRE(again.status == PreparationStatus::kReady);
  CHECK(again.attempts.size() == 1);
  CHECK(again.packing.generation_friction == first.packing.generation_friction);
  CHECK(again.packing.positions == first.packing.positions);
  // Three times stiffer contacts overlap a third as much: the model moves the first attempt to
  // less friction than the earlier one's, so as to jam as dense as it did.
  const PreparedSample stiffer = PrepareWith(sample, 1.8e5, 0.5, from_first);
  REQUIRE(!stiffer.attempts.empty());
  CHECK(stiffer.attempts.front().friction < first.packing.generation_friction);
  CHECK(stiffer.status == PreparationStatus::kReady);
}

TEST_CASE("a porosity looser than the model's friction holds is refused, naming that friction",
          "[protocol][preparation]") {
  // With friction 0.02 the loosest packing of this sample stands near 0.40: 0.44 cannot be
  // prepared with more friction either, since it collapses when the model's friction takes over.
  const PreparedSample p = PrepareWith(SearchedSmallSample(0.44), 6e4, 0.02);
  REQUIRE(p.status == PreparationStatus::kUnreachablePorosity);
  CHECK_THAT(p.message, Catch::Contains("looser than the compaction method reaches"));
  CHECK_THAT(p.message, Catch::Contains("compaction_friction 0 to 0.02, the model's friction"));
  // Every attempt stayed at or below the model's friction.
  for (const PreparationAttempt& a : p.attempts) CHECK(a.friction <= 0.02);
  CHECK_THAT(p.message, Catch::Contains("sample.max_generation_friction allows more"));
}

TEST_CASE(
    "allowed to, the search prepares with more friction than the model's and measures the "
    "porosity after the model's friction took over",
    "[protocol][preparation]") {
  // Friction 0.02 holds nothing near 0.44, even from a packing jammed at friction 0.8: the search
  // goes up to sample.max_generation_friction, then refuses with the range it measured there.
  SampleOptions sample = SearchedSmallSample(0.44);
  sample.generation_friction_above_model = true;
  sample.max_generation_friction = 0.8;
  const PreparedSample p = PrepareWith(sample, 6e4, 0.02);
  REQUIRE(p.status == PreparationStatus::kUnreachablePorosity);
  CHECK_THAT(p.message, Catch::Contains("compaction_friction 0 to 0.8)"));
  CHECK_THAT(p.message, !Catch::Contains("the model's friction"));
  double most = 0.0;
  for (const PreparationAttempt& a : p.attempts) {
    CHECK(a.friction <= 0.8);
    most = std::max(most, a.friction);
  }
  REQUIRE(most == 0.8);
  // The porosity of the attempt at 0.8 is the one after consolidation with the model's 0.02:
  // the same as a packing prepared at fixed friction 0.8 for that model, and well below what
  // friction 0.8 jams at when it stays (the loosest compaction packings, about 0.44-0.45).
  SampleOptions fixed = sample;
  fixed.auto_generation_friction = false;
  fixed.generation_friction = 0.8;
  const PreparedSample at_fixed = PrepareWith(fixed, 6e4, 0.02);
  REQUIRE(at_fixed.status == PreparationStatus::kReady);
  const PreparedSample kept = PrepareWith(fixed, 6e4, 0.8);
  REQUIRE(kept.status == PreparationStatus::kReady);
  for (const PreparationAttempt& a : p.attempts) {
    if (a.friction == 0.8) CHECK(a.porosity == at_fixed.packing.porosity);
  }
  CHECK(at_fixed.packing.porosity < kept.packing.porosity - 0.01);
}

TEST_CASE("porosity subtracts the lenses of touching spheres and the caps beyond the walls",
          "[measure][porosity]") {
  Engine engine(UndampedOptions(1e-7), Model(6e4, 6e4, 0.0));
  const double R = 5e-3, H = 6e-3, r = 1e-3;
  AddSampleWalls(R, 0.0, H, Model(6e4, 6e4, 0.0).linear, &engine);
  // Two spheres 1.8 mm apart (0.2 mm overlap) in the middle; a third 0.1 mm into the bottom
  // platen and a fourth 0.05 mm into the lateral wall.
  engine.AddParticle(Vec3(-0.9e-3, 0, 3e-3), r, kDensity);
  engine.AddParticle(Vec3(0.9e-3, 0, 3e-3), r, kDensity);
  engine.AddParticle(Vec3(0, 3e-3, 0.9e-3), r, kDensity);
  engine.AddParticle(Vec3(R - 0.95e-3, 0, 3e-3), r, kDensity);
  engine.RefreshContactList();
  const double lens = SphereIntersectionVolume(r, r, 1.8e-3);
  // Lens of two equal spheres with overlap s: pi s^2 (4 r + d) / 12 ... with d = 2 r - s.
  CHECK(lens == Approx(kPi * 0.2e-3 * 0.2e-3 * (4.0 * r + 1.8e-3) / 12.0).epsilon(1e-12));
  auto cap = [r](double h) { return kPi * h * h * (3.0 * r - h) / 3.0; };
  // The cylinder's cap is taken as a plane's (its radius is 5 sphere radii here; the tolerance
  // covers the curvature).
  CHECK(OverlapVolume(engine) == Approx(lens + cap(0.1e-3) + cap(0.05e-3)).epsilon(0.02));
  const double solid = 4.0 * 4.0 / 3.0 * kPi * r * r * r;
  CHECK(SolidVolume(engine) == Approx(solid).epsilon(1e-12));
  CHECK(SamplePorosity(engine) ==
        Approx(1.0 - (solid - OverlapVolume(engine)) / (kPi * R * R * H)).epsilon(1e-12));
}

TEST_CASE("a packing rebuilt into an engine keeps its contacts' shear springs",
          "[protocol][preparation]") {
  SampleOptions sample = SearchedSmallSample(0.42);
  sample.auto_generation_friction = false;
  sample.generation_friction = 0.3;
  const PreparedSample prepared = PrepareWith(sample, 6e4, 0.3);
  REQUIRE(prepared.status == PreparationStatus::kReady);
  const std::vector<ShearSpring>& saved = prepared.packing.shear_springs;
  REQUIRE(saved.size() > 1000);
  std::map<std::pair<int, int>, Vec3> by_pair;
  double largest = 0.0;
  for (const ShearSpring& s : saved) {
    by_pair[{s.first, s.second}] = s.force;
    largest = std::max(largest, Norm(s.force));
  }
  CHECK(largest > 0.0);
  const std::unique_ptr<Engine> rebuilt =
      BuildEngineFromPacking(prepared.packing, EngineOptions(), Model(6e4, 6e4 / 1.33, 0.3),
                             Model(6e4, 6e4 / 1.33, 0).linear);
  int matched = 0;
  for (const ShearSpring& s : rebuilt->ShearSprings()) {
    // The pair may be listed the other way round: then the force is the other particle's.
    const auto same = by_pair.find({s.first, s.second});
    const auto swapped = by_pair.find({s.second, s.first});
    if (same != by_pair.end()) {
      CHECK(Norm(s.force - same->second) == Approx(0.0).margin(1e-15));
      ++matched;
    } else if (swapped != by_pair.end()) {
      CHECK(Norm(s.force + swapped->second) == Approx(0.0).margin(1e-15));
      ++matched;
    }
  }
  CHECK(matched == static_cast<int>(saved.size()));
}
