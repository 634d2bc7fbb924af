// The wall servo of eq. 1 (docs/paper_facts.md): a wall in contact with Nc particles of normal
// stiffness Kn_w changes its force by dF = Kn_w Nc u_w dt when it moves at u_w for one step.
// Solving for the u_w that removes a fraction `gain` of the stress error sigma - sigma_target over
// the wall area A in one step:
//     u_w = gain * (sigma - sigma_target) * A / (Kn_w Nc dt)       (positive = away from sample)
// With gain < 1 the stress approaches its target geometrically without overshoot.
//
// Eq. 1 alone is a proportional controller: while the sample keeps pushing the wall (a platen
// shearing the sample makes the lateral wall move out steadily) it lags by the stress that drives
// the needed speed, about u_needed Kn_w Nc dt / (gain A): ~1 % for the paper's sample at
// I = 1e-3. WallServo adds an integral of the proportional speed, which learns that steady speed
// and removes the lag (tests/kernel/protocol: drained radial stress within 1 %).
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

// Eq. 1 plus integral action. `integral_fraction` of the proportional speed is accumulated per
// step (a time constant of 1 / integral_fraction steps, slow against the wall's own response).
class WallServo {
 public:
  double OutwardSpeed(double stress, double target, double area, double stiffness_sum, double dt,
                      double gain, double max_speed, double integral_fraction) {
    const double proportional =
        ServoOutwardSpeed(stress, target, area, stiffness_sum, dt, gain, max_speed);
    if (stiffness_sum > 0.0) {
      integral_ = std::clamp(integral_ + integral_fraction * proportional, -max_speed, max_speed);
    }
    return std::clamp(proportional + integral_, -max_speed, max_speed);
  }
  void Reset() { integral_ = 0.0; }

 private:
  double integral_ = 0.0;  // m/s
};

}  // namespace triaxcal::kernel
