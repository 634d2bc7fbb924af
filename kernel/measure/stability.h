// Whether the time step is stable for the contacts the particles have now.
//
// The step is chosen as a safety factor times sqrt(m_min / k_max), a one-contact estimate; a
// particle with n contacts vibrates faster. For the undamped linear system M u'' = -K u, central
// differences are stable only if dt < 2 / omega_max, and omega_max^2 is the largest Rayleigh
// quotient u^T K u / u^T M u. Displacing or rotating one particle alone (its neighbours held)
// is one such u, so for every particle i
//   omega_max^2 >= lambda_max(K_t,i) / m_i   with K_t,i = sum_c [kn n n^T + ks (I - n n^T)],
//   omega_max^2 >= lambda_max(K_r,i) / I_i   with K_r,i = sum_c ks a_c^2 (I - n n^T),
// over its touching or bonded contacts c (particles and walls; n the contact normal, a the lever
// arm). A step above 2 / sqrt(either) for any particle is therefore certainly unstable; below
// it the step can still be unstable (the neighbours' motion raises omega_max by up to ~sqrt 2),
// so the check refuses only what is surely wrong and never a stable run.
#pragma once

#include <cstdint>
#include <string>

#include "kernel/engine.h"

namespace triaxcal::kernel {

struct StepStability {
  // min over particles of 2 / omega_i, s (infinity with no contacts).
  double limit_s = 0.0;
  std::int32_t particle_id = -1;  // stable id of the particle that sets it
  int contacts = 0;               // its touching or bonded contacts (walls included)
  bool rotational = false;        // its rotational mode sets it (else translational)
};

StepStability StabilityLimit(const Engine& engine);

// "" if the engine's time step is within StabilityLimit, else why not, naming `stage` and the
// setting to change. The protocols ask every kStabilityCheckInterval steps (one check costs
// about three steps' work on a paper-size sample: ~0.3 % of the run).
std::string UnstableStepMessage(const Engine& engine, const std::string& stage);
constexpr long kStabilityCheckInterval = 1000;

}  // namespace triaxcal::kernel
