// Normal sub-models: the elastic normal force of a contact from its overlap (LAMMPS GRANULAR's
// "normal" sub-model; a Hertz model goes beside this one). Each is a small struct built once per
// pass from the contact parameters, whose functions are branch-free arithmetic on one contact's
// doubles, so that the scalar code and the SIMD pass run the same formula (contact_law.h).
#pragma once

namespace triaxcal::kernel {

// Linear spring (PFC's "linear" model, LAMMPS's "hooke"): Fn = kn * overlap, N, compressive
// positive; negative (tension) for a bonded contact pulled apart (contact_bond.h decides whether
// it carries it).
struct HookeNormal {
  double stiffness = 0.0;  // kn, N/m

  double Force(double overlap) const { return stiffness * overlap; }
};

}  // namespace triaxcal::kernel
