// Small builders shared by the kernel tests.
#pragma once

#include <iostream>

#include "kernel/core/constants.h"
#include "kernel/engine.h"
#include "kernel/measure/measurements.h"
#include "kernel/protocol/cylindrical_sample.h"
#include "kernel/protocol/triaxial_test.h"

namespace triaxcal::kernel::testing {

// Ends a test that cannot test anything on this build, visibly: the line it prints makes ctest
// report the test skipped (SKIP_REGULAR_EXPRESSION in CMakeLists.txt), where a WARN and a pass
// looked like a pass. Call it, then return.
inline void SkipTest(const char* why) {
  std::cout << "TRIAXCAL_TEST_SKIPPED: " << why << std::endl;
}

constexpr double kDensity = 2700.0;  // kg/m^3, the paper's assumed grain density

inline double SphereMass(double radius) { return kDensity * 4.0 / 3.0 * kPi * std::pow(radius, 3); }

// An engine with no local damping (so analytic free-body answers apply), a fixed time step and
// no reordering (so small tests can address particles by index).
inline EngineOptions UndampedOptions(double time_step) {
  EngineOptions o;
  o.local_damping = 0.0;
  o.time_step = time_step;
  o.reorder_particles = false;
  o.threads = 1;
  return o;
}

inline ContactModel Model(double kn, double ks, double friction) {
  ContactModel m;
  m.linear.normal_stiffness = kn;
  m.linear.shear_stiffness = ks;
  m.linear.friction = friction;
  return m;
}

// Two equal spheres of radius `radius` meeting head-on at relative speed `speed` (m/s, each at
// half of it) under `model`, stepped at `time_step` until they part: the time they touched, s,
// and the restitution (parting over meeting speed).
struct Collision {
  double duration = 0.0;
  double restitution = 0.0;
};
inline Collision CollideHeadOn(const ContactModel& model, double radius, double speed,
                               double time_step) {
  Engine engine(UndampedOptions(time_step), model);
  engine.AddParticle(Vec3(-radius - 1e-7, 0, 0), radius, kDensity);
  engine.AddParticle(Vec3(radius + 1e-7, 0, 0), radius, kDensity);
  engine.particles().velocity[0] = Vec3(0.5 * speed, 0, 0);
  engine.particles().velocity[1] = Vec3(-0.5 * speed, 0, 0);
  long in_contact = 0;
  bool touched = false;
  for (long s = 0; s < 100000; ++s) {
    engine.Step();
    const bool active = ActiveContactCount(engine) > 0;
    in_contact += active;
    touched = touched || active;
    if (touched && !active) break;
  }
  const Particles& p = engine.particles();
  return {in_contact * engine.time_step(), (p.velocity[1].x - p.velocity[0].x) / speed};
}

// A small cylindrical sample (12 x 16 mm, radii 0.5-0.8 mm, about 1,000 spheres) that builds in
// a second or two: for tests that need a dense packing with walls, not the paper's sample.
inline SampleOptions SmallSampleOptions() {
  SampleOptions sample;
  // Grown in fixed walls, so BuildCylindricalSample alone gives a dense packing (the default
  // method, compaction, leaves the compaction to the servo).
  sample.method = PreparationMethod::kRadiusExpansion;
  sample.diameter = 12e-3;
  sample.height = 16e-3;
  sample.radius_min = 0.5e-3;
  sample.radius_max = 0.8e-3;
  sample.growth_steps = 1000;
  sample.max_settle_steps = 500;
  return sample;
}

// A triaxial test on a small sample (12 mm across, radii 0.5-0.8 mm: D / d = 9, about 1,000
// spheres per 18 mm of height) with Table 2's contacts (kn 60 kN/m, kn / ks 1.33, mu 0.5) and
// frictionless walls, at 100 kPa, a curve row every 0.2 % of strain: the tests set the height,
// density, strain, rate and threads they need.
inline TriaxialOptions SmallTriaxialTest(double height) {
  TriaxialOptions o;
  o.sample.diameter = 12e-3;
  o.sample.height = height;
  o.sample.radius_min = 0.5e-3;
  o.sample.radius_max = 0.8e-3;
  o.sample.growth_steps = 2000;
  o.contact = Model(6e4, 6e4 / 1.33, 0.5);
  o.wall_contact = o.contact.linear;
  o.wall_contact.friction = 0.0;
  o.confining_stress = 100e3;
  o.output_interval = 0.002;
  return o;
}

// SmallTriaxialTest 12 mm high at a porosity its preparation reaches, single-threaded: a run of
// about a second that completes (the calibrate tests of what carries a run's result).
inline TriaxialOptions SmallCompletingTest(double axial_strain_end) {
  TriaxialOptions o = SmallTriaxialTest(12e-3);
  o.sample.porosity = 0.43;
  o.sample.porosity_tolerance = 0.003;
  o.measurement_radius = 4e-3;
  o.axial_strain_end = axial_strain_end;
  o.engine.threads = 1;
  return o;
}

}  // namespace triaxcal::kernel::testing
