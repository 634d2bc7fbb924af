#include "kernel/protocol/consolidation.h"

#include <algorithm>
#include <cmath>

#include "kernel/core/constants.h"
#include "kernel/core/error.h"
#include "kernel/measure/measurements.h"
#include "kernel/measure/stability.h"
#include "kernel/wall/servo.h"

namespace triaxcal::kernel {
namespace {

constexpr long kCheckInterval = 50;      // steps between convergence checks
constexpr long kObserverInterval = 250;  // steps between keep_going calls

}  // namespace

void ServoOptions::Validate() const {
  RequireInRange("servo.gain", gain, 1e-6, 1.0);
  RequireInRange("servo.relative_tolerance", relative_tolerance, 1e-6, 0.5);
  RequirePositive("servo.force_ratio_tolerance", force_ratio_tolerance);
  RequireInRange("servo.max_speed_fraction", max_speed_fraction, 1e-6, 1.0);
  RequireInRange("servo.integral_fraction", integral_fraction, 0.0, 0.5);
  RequireInRange("servo.max_consolidation_steps", max_consolidation_steps, 1, 1e10);
}

double SampleGauge::volume() { return kPi * radius() * radius() * height(); }
double SampleGauge::platen_area() { return kPi * radius() * radius(); }
double SampleGauge::lateral_area() { return 2.0 * kPi * radius() * height(); }

void SampleGauge::ServoPlatens(double target, const ServoOptions& servo, double max_speed) {
  const double dt = engine_->time_step();
  for (int k = 0; k < 2; ++k) {
    PlaneWall* wall = k == 0 ? &top() : &bottom();
    WallServo& control = k == 0 ? top_servo_ : bottom_servo_;
    const double stress = wall->tally.normal_force / platen_area();
    const double out =
        control.OutwardSpeed(stress, target, platen_area(), wall->tally.stiffness, dt, servo.gain,
                             max_speed, servo.integral_fraction);
    wall->velocity = wall->normal * (-out);  // the normal points into the sample
  }
}

void SampleGauge::ServoLateral(double target, const ServoOptions& servo, double max_speed) {
  const double dt = engine_->time_step();
  lateral().radial_velocity = lateral_servo_.OutwardSpeed(
      radial_stress(), target, lateral_area(), lateral().tally.stiffness, dt, servo.gain,
      max_speed, servo.integral_fraction);
}

double ServoMaxSpeed(const Engine& engine, const ServoOptions& servo, double target_stress,
                     const LinearContactParams& wall_law) {
  const Particles& p = engine.particles();
  double diameter_sum = 0.0;
  for (double r : p.radius) diameter_sum += 2.0 * r;
  const double d = p.size() > 0 ? diameter_sum / p.size() : 1e-3;
  // A wall contact carries about sigma d^2; its effective radius is the grain's, d / 2. (The
  // products in this order: the linear law's cap to the bit as before the Hertz law.)
  const double stiffness = wall_law.SecantNormalStiffness(target_stress * d * d, 0.5 * d);
  return servo.max_speed_fraction * target_stress * d * d / stiffness / engine.time_step();
}

ConsolidationOutcome ConsolidateIsotropically(Engine* engine, double target,
                                              const ServoOptions& servo, double max_speed,
                                              const std::function<bool(long)>& keep_going) {
  SampleGauge gauge(engine);
  ConsolidationOutcome out;
  const double tol = servo.relative_tolerance;
  for (long s = 1; s <= servo.max_consolidation_steps; ++s) {
    if (engine->time_step() <= 0.0) engine->ResetTimeStep();
    // Equal strain rates at the speed cap: each platen moves half the height, the lateral wall
    // the radius. With one cap in m/s for all three walls, a loose sample was compacted
    // radially first and axially last, and its contacts leaned vertical (fabric phi_zz -
    // (phi_xx + phi_yy) / 2 of 0.007 from a cloud, against 0.001 with equal strain rates).
    const double lateral_speed = max_speed * gauge.radius() / (0.5 * gauge.height());
    gauge.ServoPlatens(target, servo, max_speed);
    gauge.ServoLateral(target, servo, std::min(max_speed, lateral_speed));
    engine->Step();
    out.steps = s;
    if (s % kCheckInterval == 0) {
      const double et = std::fabs(gauge.top_stress() - target) / target;
      const double eb = std::fabs(gauge.bottom_stress() - target) / target;
      const double er = std::fabs(gauge.radial_stress() - target) / target;
      if (!std::isfinite(et + eb + er)) {
        out.status = ConsolidationStatus::kUnstable;
        out.message = "non-finite wall stress during consolidation";
        break;
      }
      if (s == kCheckInterval || s % kStabilityCheckInterval == 0) {
        std::string unstable = UnstableStepMessage(*engine, "consolidation");
        if (!unstable.empty()) {
          out.status = ConsolidationStatus::kUnstable;
          out.message = std::move(unstable);
          break;
        }
      }
      if (et < tol && eb < tol && er < tol &&
          UnbalancedForceRatio(*engine) < servo.force_ratio_tolerance) {
        out.status = ConsolidationStatus::kConverged;
        break;
      }
    }
    if (keep_going && s % kObserverInterval == 0 && !keep_going(s)) {
      out.status = ConsolidationStatus::kStopped;
      out.message = "stopped on request during consolidation";
      break;
    }
  }
  for (PlaneWall* wall : {&gauge.top(), &gauge.bottom()}) wall->velocity = Vec3();
  gauge.lateral().radial_velocity = 0.0;
  if (out.status == ConsolidationStatus::kNotConverged) {
    out.message = "consolidation to " + FormatMeasured(target) + " Pa did not converge within " +
                  std::to_string(out.steps) + " steps: platens " +
                  FormatMeasured(gauge.top_stress()) + " / " +
                  FormatMeasured(gauge.bottom_stress()) + " Pa, lateral " +
                  FormatMeasured(gauge.radial_stress()) + " Pa";
  }
  return out;
}

}  // namespace triaxcal::kernel
