// Small builders shared by the kernel tests.
#pragma once

#include "kernel/core/constants.h"
#include "kernel/engine.h"

namespace triaxcal::kernel::testing {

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

}  // namespace triaxcal::kernel::testing
