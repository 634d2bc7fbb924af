// The sample between its three walls, as the protocols see it: geometry and stresses from the
// current wall state (stresses = wall forces over current wall areas), and the isotropic
// consolidation loop that servo-controls all three walls to a confining stress (eq. 1).
#pragma once

#include <functional>
#include <string>

#include "kernel/engine.h"
#include "kernel/protocol/cylindrical_sample.h"
#include "kernel/wall/servo.h"

namespace triaxcal::kernel {

// The servo of eq. 1 (docs/paper_facts.md): dF = Kn_w Nc u_w dt solved for the wall velocity u_w
// that removes a fraction `gain` of the stress error in one step.
struct ServoOptions {
  // Fraction of the stress error removed per step (< 1 avoids overshoot); PFC uses ~0.5.
  double gain = 0.5;
  // Converged when every servo wall's |stress - target| / target is below this (0.5 %).
  double relative_tolerance = 0.005;
  // ... and the unbalanced-force ratio is below this.
  double force_ratio_tolerance = 0.01;
  // Largest wall speed, as a fraction of a typical contact overlap at the target stress
  // (sigma d_mean^2 / kn) per step; keeps walls from running away while few particles touch.
  double max_speed_fraction = 0.1;
  // Integral action per step, as a fraction of the proportional speed (kernel/wall/servo.h);
  // 0 = eq. 1 alone.
  double integral_fraction = 0.02;
  // Consolidation gives up after this many steps.
  long max_consolidation_steps = 200000;
  void Validate() const;
};

class SampleGauge {
 public:
  explicit SampleGauge(Engine* engine, SampleWalls walls = SampleWalls())
      : engine_(engine), walls_(walls) {}

  PlaneWall& bottom() { return engine_->planes()[walls_.bottom]; }
  PlaneWall& top() { return engine_->planes()[walls_.top]; }
  CylinderWall& lateral() { return engine_->cylinders()[walls_.lateral]; }

  double height() { return top().point.z - bottom().point.z; }
  double radius() { return lateral().radius; }
  double volume();
  double platen_area();
  double lateral_area();
  double top_stress() { return top().tally.normal_force / platen_area(); }
  double bottom_stress() { return bottom().tally.normal_force / platen_area(); }
  // Mean of both platens' normal stress, Pa.
  double axial_stress() { return 0.5 * (top_stress() + bottom_stress()); }
  double radial_stress() { return lateral().tally.normal_force / lateral_area(); }
  Vec3 center() { return Vec3(0, 0, 0.5 * (top().point.z + bottom().point.z)); }

  // Sets wall velocities from eq. 1 towards `target` (Pa), speeds capped at max_speed (m/s).
  void ServoPlatens(double target, const ServoOptions& servo, double max_speed);
  void ServoLateral(double target, const ServoOptions& servo, double max_speed);

 private:
  Engine* engine_;
  SampleWalls walls_;
  WallServo top_servo_, bottom_servo_, lateral_servo_;
};

// Largest servo wall speed for a target stress, m/s (see ServoOptions::max_speed_fraction),
// from the walls' contact law: its secant normal stiffness at the force a wall contact carries
// under that stress (LinearContactParams::SecantNormalStiffness; kn for the linear law).
double ServoMaxSpeed(const Engine& engine, const ServoOptions& servo, double target_stress,
                     const LinearContactParams& wall_law);

enum class ConsolidationStatus { kConverged, kNotConverged, kStopped, kUnstable };

struct ConsolidationOutcome {
  ConsolidationStatus status = ConsolidationStatus::kNotConverged;
  long steps = 0;
  std::string message;
};

// Servo-controls all three walls to `target` (Pa) until each wall's stress is within the
// tolerance and the unbalanced-force ratio is small. `keep_going` (may be empty) is asked every
// few hundred steps with the steps so far; returning false stops (kStopped).
ConsolidationOutcome ConsolidateIsotropically(Engine* engine, double target,
                                              const ServoOptions& servo, double max_speed,
                                              const std::function<bool(long)>& keep_going);

}  // namespace triaxcal::kernel
