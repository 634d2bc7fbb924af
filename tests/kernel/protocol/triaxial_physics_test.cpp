// The triaxial test against the physics it should show, not against its own formulas: strength
// rises with contact friction, density and confining pressure; an undrained loose sample builds
// pore pressure and a dense one dilates; the walls' stresses are the contacts' average stress.
// Every run is a ~1,000-sphere sample (12 x 18 mm, radii 0.5-0.8 mm, D / d = 9) at 100 kPa
// unless said, kn = 60 kN/m, kn / ks = 1.33, mu = 0.5, frictionless walls, inertial number 1e-3
// (8 times faster than the default: the peaks are a few % high, alike in every run compared).
// The numbers quoted were measured so (seed 1); each tolerance is about half the measured
// effect, which on this size stands clear of the packing-to-packing scatter (dense, seeds 1-4:
// 27.0-29.6 degrees, q_peak 167-195 kPa; the friction effect was 7.0-8.1 degrees in each).
// About 3-5 s per test on one thread.
#include <catch2/catch.hpp>
#include <cmath>
#include <memory>
#include <vector>

#include "kernel/measure/average_stress.h"
#include "kernel/protocol/consolidation.h"
#include "kernel/protocol/triaxial_test.h"
#include "tests/kernel/test_helpers.h"

using namespace triaxcal::kernel;

namespace {

constexpr double kDegrees = 180.0 / 3.14159265358979323846;

// Generation friction (no density search): 0 packs densest (porosity 0.404 after consolidation
// at 100 kPa), 0.1 medium (0.424), 0.8 loose (0.451; looser is not reached on this size).
TriaxialOptions PhysicsTest(double generation_friction, double confining_stress) {
  TriaxialOptions o = testing::SmallTriaxialTest(18e-3);
  o.sample.auto_generation_friction = false;
  o.sample.generation_friction = generation_friction;
  o.confining_stress = confining_stress;
  o.axial_strain_end = 0.04;  // past the dense samples' peak (2-3 %)
  o.inertial_number = 1e-3;
  o.measurement_radius = 4e-3;
  // One thread: ctest runs two tests at once on the two cores (results do not depend on it).
  o.engine.threads = 1;
  return o;
}

std::shared_ptr<const Packing> Prepare(const TriaxialOptions& o) {
  const PreparedSample p = PrepareSample(o.sample, o.engine, o.contact.linear, o.wall_contact,
                                         o.confining_stress, o.servo, PreparationStart(), nullptr);
  REQUIRE(p.status == PreparationStatus::kReady);
  return std::make_shared<const Packing>(p.packing);
}

TriaxialResult Run(TriaxialOptions o, std::shared_ptr<const Packing> packing) {
  o.packing = std::move(packing);
  const TriaxialResult r = RunTriaxialTest(o);
  REQUIRE(r.status == TriaxialStatus::kCompleted);
  REQUIRE(r.time_step_over_limit <= 1.0);
  return r;
}

// The peak of the curve averaged over 1 % of strain (5 rows): the deviator of a 1,000-sphere
// sample jumps by ~3 % from row to row as force chains buckle, which a one-row maximum would
// pick up.
struct Peak {
  double deviator = 0.0, axial = 0.0, radial = 0.0, excess_pore_pressure = 0.0;  // Pa
  // Mobilised friction angle at it, sin phi = (s1' - s3') / (s1' + s3'), degrees.
  double friction_angle() const {
    return std::asin((axial - radial) / (axial + radial)) * kDegrees;
  }
};

Peak SmoothedPeak(const std::vector<CurvePoint>& curve) {
  constexpr std::size_t kWindow = 5;
  Peak best;
  best.deviator = -INFINITY;
  for (std::size_t k = 0; k + kWindow <= curve.size(); ++k) {
    Peak mean;
    for (std::size_t i = k; i < k + kWindow; ++i) {
      mean.deviator += curve[i].deviator / kWindow;
      mean.axial += curve[i].axial_stress / kWindow;
      mean.radial += curve[i].radial_stress / kWindow;
      mean.excess_pore_pressure += curve[i].excess_pore_pressure / kWindow;
    }
    if (mean.deviator > best.deviator) best = mean;
  }
  return best;
}

}  // namespace

TEST_CASE("the peak friction angle of a dense sample rises with contact friction",
          "[kernel][protocol][physics]") {
  // Measured: 19.3 degrees at mu 0.2, 27.3 at 0.5 (the same packing, consolidated and sheared
  // with each friction).
  TriaxialOptions o = PhysicsTest(0.0, 100e3);
  const std::shared_ptr<const Packing> dense = Prepare(o);
  o.contact.linear.friction = 0.2;
  const Peak low = SmoothedPeak(Run(o, dense).curve);
  o.contact.linear.friction = 0.5;
  const Peak high = SmoothedPeak(Run(o, dense).curve);
  INFO("friction angle " << low.friction_angle() << " and " << high.friction_angle() << " deg");
  CHECK(high.friction_angle() - low.friction_angle() > 4.0);
}

TEST_CASE("the peak friction angle rises with density and the loose sample contracts",
          "[kernel][protocol][physics]") {
  // Measured at mu 0.5 to 4 %: 27.3 / 21.9 / 13.8 degrees at porosity 0.404 / 0.424 / 0.451;
  // the dense sample dilates (-1.3 % volumetric strain), the loose one contracts (+1.9 %).
  std::vector<TriaxialResult> runs;
  for (const double generation_friction : {0.0, 0.1, 0.8}) {
    const TriaxialOptions o = PhysicsTest(generation_friction, 100e3);
    runs.push_back(Run(o, Prepare(o)));
  }
  for (std::size_t k = 1; k < runs.size(); ++k) {
    const Peak denser = SmoothedPeak(runs[k - 1].curve), looser = SmoothedPeak(runs[k].curve);
    INFO("porosity " << runs[k - 1].porosity_consolidated << ": " << denser.friction_angle()
                     << " deg; porosity " << runs[k].porosity_consolidated << ": "
                     << looser.friction_angle() << " deg");
    // The generation friction orders the densities (0.01 is the scatter of a packing's
    // porosity at one friction on this size).
    CHECK(runs[k].porosity_consolidated > runs[k - 1].porosity_consolidated + 0.01);
    CHECK(denser.friction_angle() - looser.friction_angle() > 2.5);
  }
  // Dilation and contraction, compression positive: half the measured strains.
  CHECK(runs.front().curve.back().volumetric_strain < -0.006);
  CHECK(runs.back().curve.back().volumetric_strain > 0.009);
}

TEST_CASE("the peak deviator of a dense sample rises with confining pressure",
          "[kernel][protocol][physics]") {
  // At a constant friction angle q_peak is proportional to the confining pressure: doubling it
  // doubles q. With linear contacts the angle changes a little with pressure (more overlap,
  // each packing prepared at its own pressure); measured q_peak 170 / 384 / 755 kPa at
  // 100 / 200 / 400 kPa (27.3 / 29.3 / 29.0 degrees).
  // At least 1.6 times per doubling: q rising with the pressure at a friction angle within a
  // few degrees of the same.
  double previous = 0.0;
  for (const double pressure : {100e3, 200e3, 400e3}) {
    const TriaxialOptions o = PhysicsTest(0.0, pressure);
    const Peak peak = SmoothedPeak(Run(o, Prepare(o)).curve);
    INFO("confining " << pressure << " Pa: q_peak " << peak.deviator << " Pa, "
                      << peak.friction_angle() << " deg");
    CHECK(peak.deviator > 1.2 * pressure);  // a dense sample: phi above 20 degrees
    if (previous > 0.0) CHECK(peak.deviator > 1.6 * previous);
    previous = peak.deviator;
  }
}

TEST_CASE(
    "undrained: a loose sample's pore pressure is positive at its peak and a dense one's "
    "turns negative",
    "[kernel][protocol][physics]") {
  // Constant volume: a loose packing that would contract sheds effective stress to the pore
  // fluid (u = sigma_c0 - sigma_r' > 0), peaks early and low and keeps losing strength (static
  // liquefaction); a dense one first contracts a little, then would dilate, so u falls through
  // zero and the effective stress rises. Measured to 3 %: loose q_peak 20 kPa (averaged over
  // 0-1 %) with u = +42 kPa there and +94 kPa at the end; dense u at most +24 kPa (near
  // 0.4 %), -33 kPa at 3 %.
  TriaxialOptions loose = PhysicsTest(0.8, 100e3);
  loose.drainage = Drainage::kUndrained;
  loose.axial_strain_end = 0.03;
  const TriaxialResult l = Run(loose, Prepare(loose));
  const Peak loose_peak = SmoothedPeak(l.curve);
  INFO("loose: q_peak " << loose_peak.deviator << " Pa, u there " << loose_peak.excess_pore_pressure
                        << " Pa, at the end " << l.curve.back().excess_pore_pressure << " Pa");
  CHECK(loose_peak.excess_pore_pressure > 0.2 * 100e3);
  CHECK(l.curve.back().excess_pore_pressure > loose_peak.excess_pore_pressure);
  CHECK(l.curve.back().deviator < loose_peak.deviator);

  TriaxialOptions dense = PhysicsTest(0.0, 100e3);
  dense.drainage = Drainage::kUndrained;
  dense.axial_strain_end = 0.03;
  const TriaxialResult d = Run(dense, Prepare(dense));
  double u_max = 0.0;
  for (const CurvePoint& c : d.curve) u_max = std::max(u_max, c.excess_pore_pressure);
  INFO("dense: u at most " << u_max << " Pa, at the end " << d.curve.back().excess_pore_pressure
                           << " Pa");
  CHECK(u_max > 0.05 * 100e3);                                 // contracts first
  CHECK(d.curve.back().excess_pore_pressure < -0.15 * 100e3);  // then dilates
  CHECK(d.curve.back().deviator > 2.0 * loose_peak.deviator);
}

TEST_CASE("the wall stresses are the Love-Weber average of the contact forces",
          "[kernel][protocol][physics]") {
  // What the gauge reports (platen forces over the platen area, the lateral wall's over its
  // area) against -(1 / V) sum f (x) l over every contact, the wall contacts' half-branches
  // included, V the walls' enclosure (kernel/measure/average_stress.h). They agree in static
  // equilibrium; the unbalanced forces make the difference. Consolidated (unbalanced-force
  // ratio < 0.01): measured 0.28 % axially, 0.16 % radially. Sheared drained at I = 2.5e-4 to
  // 1.5 %: 0.11 % and 0.30 % (at I = 1e-3 0.6 % and 0.8 %: the gap grows with the rate, the
  // unbalanced forces' doing).
  TriaxialOptions o = PhysicsTest(0.0, 100e3);
  const std::shared_ptr<const Packing> packing = Prepare(o);
  const std::unique_ptr<Engine> engine =
      BuildEngineFromPacking(*packing, o.engine, o.contact, o.wall_contact);
  SampleGauge gauge(engine.get());
  const double max_speed = ServoMaxSpeed(*engine, o.servo, o.confining_stress, o.wall_contact);
  REQUIRE(ConsolidateIsotropically(engine.get(), o.confining_stress, o.servo, max_speed, nullptr)
              .status == ConsolidationStatus::kConverged);
  auto compare = [&](double tolerance) {
    const Eigen::Matrix3d sigma = AverageStress(*engine, gauge.volume());
    const double radial = 0.5 * (sigma(0, 0) + sigma(1, 1));
    INFO("axial: gauge " << gauge.axial_stress() << " Pa, contacts " << sigma(2, 2)
                         << " Pa; radial: gauge " << gauge.radial_stress() << " Pa, contacts "
                         << radial << " Pa");
    CHECK(sigma(2, 2) == Approx(gauge.axial_stress()).epsilon(tolerance));
    CHECK(radial == Approx(gauge.radial_stress()).epsilon(tolerance));
    // Torques balance too: the antisymmetric part is round-off against the stress.
    CHECK(std::fabs(sigma(0, 2) - sigma(2, 0)) < 1e-3 * sigma(2, 2));
  };
  compare(0.005);
  // Drained shearing as the protocol does it: platens at a constant speed, lateral servo.
  double d_sum = 0.0;
  for (double r : engine->particles().radius) d_sum += 2.0 * r;
  const double d_mean = d_sum / static_cast<double>(engine->particles().size());
  const double rate = 2.5e-4 * std::sqrt(o.confining_stress / o.sample.particle_density) / d_mean;
  const double h0 = gauge.height();
  gauge.top().velocity = gauge.top().normal * (0.5 * rate * h0);
  gauge.bottom().velocity = gauge.bottom().normal * (0.5 * rate * h0);
  while ((h0 - gauge.height()) / h0 < 0.015) {
    gauge.ServoLateral(o.confining_stress, o.servo, max_speed);
    engine->Step();
  }
  REQUIRE(gauge.axial_stress() > 2.0 * o.confining_stress);  // sheared: near its peak
  compare(0.01);
}
