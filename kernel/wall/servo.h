// The wall servo of eq. 1 (FACTS.md): a wall in contact with Nc particles of normal stiffness
// Kn_w changes its force by dF = Kn_w Nc u_w dt when it moves at u_w for one step. Solving for
// the u_w that removes a fraction `gain` of the stress error sigma - sigma_target over the wall
// area A in one step:
//     u_w = gain * (sigma - sigma_target) * A / (Kn_w Nc dt)       (positive = away from sample)
// With gain < 1 the stress approaches its target geometrically without overshoot.
#pragma once

#include <algorithm>

namespace triaxcal::kernel {

// Outward wall speed, m/s. `stiffness_sum` = Kn_w Nc (N/m) from the wall's tally. With no
// particle touching the wall moves inward at `max_speed`; the speed is capped at `max_speed`.
inline double ServoOutwardSpeed(double stress, double target, double area, double stiffness_sum,
                                double dt, double gain, double max_speed) {
  if (stiffness_sum <= 0.0) return -max_speed;
  const double speed = gain * (stress - target) * area / (stiffness_sum * dt);
  return std::clamp(speed, -max_speed, max_speed);
}

}  // namespace triaxcal::kernel
