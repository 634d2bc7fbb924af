// Whether the time step is stable for the contacts the particles have now.
//
// The step is chosen as a safety factor times sqrt(m_min / k_max), a one-contact estimate; a
// particle with several contacts vibrates faster, and neighbours vibrate together. Central
// differences on the undamped linear system M u'' = -K u are stable only if dt < 2 / omega_max,
// omega_max^2 = lambda_max(M^-1/2 K M^-1/2), and omega_max itself is found here: K is the
// stiffness of every touching or bonded contact (particle pairs and walls) as the springs of
// the linear model, kn along the normal and ks in the tangent plane (a sliding contact is softer,
// so this is the stiffest the network can be), acting at the contact point, so tangential
// springs couple translation and rotation: six degrees of freedom per particle. K is applied
// without being stored (one pass over the contacts) and Lanczos iteration finds its largest
// eigenvalue; the small tridiagonal problem is Eigen's.
//
// Damping lowers the limit, as stepping bonded clusters on either side of it shows
// (tests/kernel/stability_test.cpp):
// - local damping (PFC's, -alpha |F| sign(v) with v half a step old) adds its whole alpha to the
//   restoring force of the fastest mode, whose velocity changes sign every step: the limit is
//   2 / (omega_max sqrt(1 + alpha)), 0.767 of the undamped one at the default alpha 0.7
//   (matched to 1 % for alpha 0.3-0.9);
// - viscous dashpots c = 2 zeta sqrt(m* k) damp the fastest mode with the ratio
//   zeta_eff = beta omega / 2, beta the largest c / k; central differences with a lagged
//   velocity then need omega dt < 2 (sqrt(1 + zeta_eff^2) - zeta_eff), with omega the frequency
//   that local damping leaves. An estimate (contact dashpots need not damp modes separately),
//   within 3 % of the stepped limit for zeta 0.05-0.2 with and without local damping.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "kernel/engine.h"

namespace triaxcal::kernel {

// The mass-scaled stiffness A = M^-1/2 K M^-1/2 of the engine's contacts now. Coordinates: six
// per particle in storage order, (x, y, z) displacement times sqrt(m), then rotation times
// sqrt(I).
class NetworkStiffness {
 public:
  explicit NetworkStiffness(const Engine& engine);

  long dimension() const { return 6 * static_cast<long>(inv_sqrt_mass_.size()); }
  long springs() const { return static_cast<long>(springs_.size()); }
  // y = A x.
  void Apply(const Eigen::VectorXd& x, Eigen::VectorXd* y) const;
  // The largest dashpot coefficient over stiffness, c / k = 2 zeta sqrt(m* / k), of any spring, s.
  double damping_time() const { return damping_time_; }

 private:
  void NoteDamping(const LinearContactParams& law, double effective_mass);

  struct Spring {
    std::int32_t i, j;    // particles; j = -1 for a wall
    Vec3 normal;          // from i towards j (or the wall)
    double arm_i, arm_j;  // centre to contact point, m (arm_j = 0 for a wall)
    double kn, ks;        // N/m
  };
  std::vector<Spring> springs_;
  std::vector<double> inv_sqrt_mass_, inv_sqrt_inertia_;
  double damping_time_ = 0.0;
};

struct NetworkStability {
  // Largest natural frequency of the undamped network found (a lower bound of the true one).
  double omega_max_rad_s = 0.0;
  // Lanczos residual: some eigenvalue of A lies within this of omega_max^2, rad^2/s^2.
  double residual = 0.0;
  double undamped_limit_s = 0.0;  // 2 / omega_max (infinity with no contacts)
  double limit_s = 0.0;           // with the engine's local and viscous damping (above)
  int iterations = 0;
  long springs = 0;
};

// Iterates until the residual is below `relative_tolerance` of omega_max^2 or `max_iterations`.
// Single-threaded, with a fixed start vector: the same state gives the same bits.
NetworkStability NetworkStabilityLimit(const Engine& engine, int max_iterations = 300,
                                       double relative_tolerance = 1e-4);

// "" if the engine's time step is within `network`'s limit, else why not, naming `stage` and the
// setting to change. The protocols check at consolidation's first check, when shearing starts and
// every kStabilityCheckInterval steps: one check costs ~11 ms on a paper-size sample (25 Lanczos
// iterations), ~14 steps on one thread, ~0.3 % of the steps between checks.
std::string UnstableStepMessage(const Engine& engine, const NetworkStability& network,
                                const std::string& stage);
inline std::string UnstableStepMessage(const Engine& engine, const std::string& stage) {
  return UnstableStepMessage(engine, NetworkStabilityLimit(engine), stage);
}
constexpr long kStabilityCheckInterval = 5000;

}  // namespace triaxcal::kernel
