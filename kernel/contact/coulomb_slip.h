// Coulomb's friction limit on a contact's shear force, |Fs| <= mu Fn (sliding when reached).
#pragma once

#include <cmath>

namespace triaxcal::kernel {

struct CoulombSlip {
  double friction = 0.0;  // mu (-)

  // The largest shear force the normal force `normal_force` (N) allows, N.
  double Limit(double normal_force) const { return friction * normal_force; }
  // The factor that brings a shear force of squared magnitude `shear2` (N^2) back onto the
  // limit `limit` (N): limit / |Fs| above it, 1 within it. Branch-free (a select).
  static double Scale(double limit, double shear2) {
    return shear2 > limit * limit ? limit / std::sqrt(shear2) : 1.0;
  }
  static bool Slides(double limit, double shear2) { return shear2 > limit * limit; }
};

}  // namespace triaxcal::kernel
