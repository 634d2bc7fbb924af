// Damping sub-models: viscous dashpots on a contact's relative velocity (LAMMPS GRANULAR's
// "damping" sub-model). Only the scalar contact code applies them (linear_contact.h): the SIMD
// pass runs the undamped models, PFC's default, and the engine sends damped ones to the scalar
// pass.
#pragma once

#include <cmath>

namespace triaxcal::kernel {

// Dashpots as fractions of critical damping (docs/paper_facts.md, "contact model"): c = 2 zeta
// sqrt(m* k) for the normal spring (kn) and the shear spring (ks), m* the pair's effective mass.
// The shear dashpot acts only while the contact does not slide (the caller's rule, contact_law.h).
struct ViscousDamping {
  double normal_ratio = 0.0;  // zeta_n (-)
  double shear_ratio = 0.0;   // zeta_s (-)

  bool Acts() const { return normal_ratio > 0.0 || shear_ratio > 0.0; }
  // Dashpot coefficients, N/(m/s), for an effective mass, kg, and a spring stiffness, N/m.
  double NormalCoefficient(double effective_mass, double normal_stiffness) const {
    return 2.0 * normal_ratio * std::sqrt(effective_mass * normal_stiffness);
  }
  double ShearCoefficient(double effective_mass, double shear_stiffness) const {
    return 2.0 * shear_ratio * std::sqrt(effective_mass * shear_stiffness);
  }
};

}  // namespace triaxcal::kernel
