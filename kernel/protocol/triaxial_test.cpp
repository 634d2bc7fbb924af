#include "kernel/protocol/triaxial_test.h"

#include <omp.h>

#include <algorithm>
#include <cmath>

#include "kernel/core/constants.h"
#include "kernel/core/error.h"
#include "kernel/measure/measurements.h"
#include "kernel/wall/servo.h"

namespace triaxcal::kernel {
namespace {

constexpr long kObserverInterval = 250;   // steps between observer calls
constexpr long kConvergenceInterval = 50; // steps between consolidation convergence checks

// The sample between its walls: geometry and stresses from the current wall state.
class SampleGauge {
 public:
  explicit SampleGauge(Engine* engine) : engine_(engine) {}

  PlaneWall& bottom() { return engine_->planes()[walls_.bottom]; }
  PlaneWall& top() { return engine_->planes()[walls_.top]; }
  CylinderWall& lateral() { return engine_->cylinders()[walls_.lateral]; }

  double height() { return top().point.z - bottom().point.z; }
  double radius() { return lateral().radius; }
  double volume() { return kPi * radius() * radius() * height(); }
  double platen_area() { return kPi * radius() * radius(); }
  double lateral_area() { return 2.0 * kPi * radius() * height(); }
  // Mean of both platens' normal stress, Pa.
  double axial_stress() {
    return 0.5 * (top().tally.normal_force + bottom().tally.normal_force) / platen_area();
  }
  double radial_stress() { return lateral().tally.normal_force / lateral_area(); }
  Vec3 center() { return Vec3(0, 0, 0.5 * (top().point.z + bottom().point.z)); }

  // Servo on the platens (axial) and/or the cylinder (radial) towards `target` stress.
  void ServoPlatens(double target, const ServoOptions& servo, double max_speed) {
    const double dt = engine_->time_step();
    for (PlaneWall* wall : {&top(), &bottom()}) {
      const double stress = wall->tally.normal_force / platen_area();
      const double out = ServoOutwardSpeed(stress, target, platen_area(), wall->tally.stiffness, dt,
                                           servo.gain, max_speed);
      wall->velocity = wall->normal * (-out);  // the normal points into the sample
    }
  }
  void ServoLateral(double target, const ServoOptions& servo, double max_speed) {
    const double dt = engine_->time_step();
    lateral().radial_velocity =
        ServoOutwardSpeed(radial_stress(), target, lateral_area(), lateral().tally.stiffness, dt,
                          servo.gain, max_speed);
  }

 private:
  Engine* engine_;
  SampleWalls walls_;
};

bool Finite(double v) { return std::isfinite(v); }

}  // namespace

std::string TriaxialStatusName(TriaxialStatus status) {
  switch (status) {
    case TriaxialStatus::kCompleted: return "completed";
    case TriaxialStatus::kStopped: return "stopped";
    case TriaxialStatus::kUnreachablePorosity: return "unreachable_porosity";
    case TriaxialStatus::kServoDidNotConverge: return "servo_did_not_converge";
    case TriaxialStatus::kUnstable: return "unstable";
  }
  return "unknown";
}

void ServoOptions::Validate() const {
  RequireInRange("servo.gain", gain, 1e-6, 1.0);
  RequireInRange("servo.relative_tolerance", relative_tolerance, 1e-6, 0.5);
  RequirePositive("servo.force_ratio_tolerance", force_ratio_tolerance);
  RequireInRange("servo.max_speed_fraction", max_speed_fraction, 1e-6, 1.0);
  RequireInRange("servo.max_consolidation_steps", max_consolidation_steps, 1, 1e10);
}

void TriaxialOptions::Validate() const {
  sample.Validate();
  engine.Validate();
  contact.Validate();
  RequireNonNegative("bond_gap", bond_gap);
  RequirePositive("wall.normal_stiffness", wall_contact.normal_stiffness);
  RequirePositive("wall.shear_stiffness", wall_contact.shear_stiffness);
  RequireNonNegative("wall.friction", wall_contact.friction);
  RequirePositive("confining_stress", confining_stress);
  RequireInRange("axial_strain_end", axial_strain_end, 1e-6, 0.5);
  RequireNonNegative("axial_strain_rate", axial_strain_rate);
  if (axial_strain_rate == 0.0) RequireInRange("inertial_number", inertial_number, 1e-7, 0.1);
  servo.Validate();
  RequirePositive("measurement_radius", measurement_radius);
  RequireInRange("output_interval", output_interval, 1e-6, 0.1);
}

TriaxialResult RunTriaxialTest(const TriaxialOptions& options, const TriaxialObserver& observer) {
  options.Validate();
  TriaxialResult result;
  const double start = omp_get_wtime();
  const double sigma_c = options.confining_stress;

  // 1. Sample. Consolidation runs with the generation friction too, so the packing keeps the
  // density it jammed at; the model's friction is set before shearing.
  SampleReport report;
  ContactModel generation_model = options.contact;
  generation_model.bond = BondStrength();  // no bonds before they are installed
  std::unique_ptr<Engine> engine = BuildCylindricalSample(
      options.sample, options.engine, generation_model, options.wall_contact, &report);
  ContactModel consolidation_model = generation_model;
  consolidation_model.linear.friction = options.sample.generation_friction;
  engine->set_contact_model(consolidation_model);
  result.particles = report.particles;
  result.porosity_generated = report.porosity;
  result.generation_friction = options.sample.generation_friction;
  result.generation_steps = report.growth_steps + report.settle_steps;
  result.time_step = engine->time_step();
  SampleGauge gauge(engine.get());

  // Mean grain diameter for the inertial number; the grain density for sqrt(p / rho).
  double diameter_sum = 0.0;
  for (double r : engine->particles().radius) diameter_sum += 2.0 * r;
  const double d_mean = diameter_sum / std::max<std::size_t>(1, engine->particles().size());
  const double rho = options.sample.particle_density;

  auto notify = [&](const char* stage, long step, double strain, double deviator,
                    double fraction) {
    if (!observer) return true;
    TriaxialProgress p;
    p.stage = stage;
    p.step = step;
    p.axial_strain = strain;
    p.target_strain = options.axial_strain_end;
    p.deviator = deviator;
    p.fraction_done = fraction;
    return observer(p);
  };
  auto finish = [&](TriaxialStatus status, const std::string& message) {
    result.status = status;
    result.message = message;
    result.wall_time_s = omp_get_wtime() - start;
    const double steps = static_cast<double>(result.consolidation_steps + result.shear_steps);
    result.particle_steps_per_s =
        result.wall_time_s > 0 ? result.particles * steps / result.wall_time_s : 0.0;
    return result;
  };

  // 2. Isotropic consolidation: all three walls servo to the confining stress.
  const double max_speed = options.servo.max_speed_fraction * sigma_c * d_mean * d_mean /
                           options.wall_contact.normal_stiffness / engine->time_step();
  auto consolidate = [&](long* steps) {
    long s = 0;
    while (s < options.servo.max_consolidation_steps) {
      gauge.ServoPlatens(sigma_c, options.servo, max_speed);
      gauge.ServoLateral(sigma_c, options.servo, max_speed);
      engine->Step();
      ++s;
      if (s % kConvergenceInterval == 0) {
        const double ea = std::fabs(gauge.axial_stress() - sigma_c) / sigma_c;
        const double et = std::fabs(gauge.top().tally.normal_force / gauge.platen_area() - sigma_c) /
                          sigma_c;
        const double eb =
            std::fabs(gauge.bottom().tally.normal_force / gauge.platen_area() - sigma_c) / sigma_c;
        const double er = std::fabs(gauge.radial_stress() - sigma_c) / sigma_c;
        const double tol = options.servo.relative_tolerance;
        if (!Finite(ea + er)) return false;
        if (et < tol && eb < tol && er < tol &&
            UnbalancedForceRatio(*engine) < options.servo.force_ratio_tolerance) {
          *steps += s;
          return true;
        }
      }
      if (s % kObserverInterval == 0 && !notify("consolidation", s, 0.0, 0.0, 0.0)) {
        *steps += s;
        return false;
      }
    }
    *steps += s;
    return false;
  };
  bool ok = consolidate(&result.consolidation_steps);
  if (ok && options.sample.generation_friction != options.contact.linear.friction) {
    // Switch to the model's friction and let the servo settle the packing again.
    ContactModel model = options.contact;
    model.bond = BondStrength();
    engine->set_contact_model(model);
    ok = consolidate(&result.consolidation_steps);
  }
  if (!ok) {
    return finish(TriaxialStatus::kServoDidNotConverge,
                  "consolidation to " + FormatValue(sigma_c) + " Pa did not converge within " +
                      std::to_string(result.consolidation_steps) + " steps: axial " +
                      FormatValue(gauge.axial_stress()) + " Pa, radial " +
                      FormatValue(gauge.radial_stress()) + " Pa");
  }
  result.porosity_consolidated = SamplePorosity(*engine);
  result.confining_stress_consolidated = gauge.radial_stress();

  // 3. Bonds at contacts within the gap, on the consolidated packing.
  engine->set_contact_model(options.contact);
  if (options.contact.bond.tensile > 0.0 || options.contact.bond.shear > 0.0) {
    result.bonds_installed = engine->InstallBonds(options.bond_gap);
  }

  // 4. Shearing.
  const double rate = options.axial_strain_rate > 0.0
                          ? options.axial_strain_rate
                          : options.inertial_number * std::sqrt(sigma_c / rho) / d_mean;
  result.axial_strain_rate = rate;
  const double h0 = gauge.height(), r0 = gauge.radius(), v0 = gauge.volume();
  const double platen_speed = 0.5 * rate * h0;
  gauge.top().velocity = gauge.top().normal * platen_speed;
  gauge.bottom().velocity = gauge.bottom().normal * platen_speed;
  const double sigma_r0 = result.confining_stress_consolidated;
  const double dt = engine->time_step();
  const long total_steps = static_cast<long>(std::ceil(options.axial_strain_end * h0 /
                                                       (2.0 * platen_speed * dt)));
  const double inscribed = std::min(r0, 0.5 * h0);
  const double sphere_radius = std::min(options.measurement_radius, inscribed);

  auto record = [&](long step) {
    CurvePoint c;
    c.step = step;
    c.axial_strain = (h0 - gauge.height()) / h0;
    c.axial_stress = gauge.axial_stress();
    c.radial_stress = gauge.radial_stress();
    c.deviator = c.axial_stress - c.radial_stress;
    c.mean_effective = (c.axial_stress + 2.0 * c.radial_stress) / 3.0;
    c.volumetric_strain = (v0 - gauge.volume()) / v0;
    c.excess_pore_pressure =
        options.drainage == Drainage::kUndrained ? sigma_r0 - c.radial_stress : 0.0;
    c.coordination_number = CoordinationInSphere(*engine, gauge.center(), sphere_radius).number;
    c.porosity = SamplePorosity(*engine);
    long intact = 0;
    const ContactList& list = engine->contacts();
    for (std::size_t k = 0; k < list.size(); ++k) intact += list.bonded[k];
    c.bonds_intact = intact;
    c.bonds_broken_tensile = engine->bond_breaks().tensile;
    c.bonds_broken_shear = engine->bond_breaks().shear;
    c.inertial_number =
        c.mean_effective > 0.0 ? rate * d_mean / std::sqrt(c.mean_effective / rho) : INFINITY;
    c.force_ratio = UnbalancedForceRatio(*engine);
    result.curve.push_back(c);
    return c;
  };
  record(0);
  double next_output = options.output_interval;
  long step = 0;
  while (true) {
    const double strain = (h0 - gauge.height()) / h0;
    if (strain >= options.axial_strain_end - 1e-12) break;
    if (options.drainage == Drainage::kDrained) {
      gauge.ServoLateral(sigma_c, options.servo, max_speed);
    } else {
      // Constant volume: choose the radius after this step so that pi R^2 H stays V0.
      const double h_next = gauge.height() - 2.0 * platen_speed * dt;
      gauge.lateral().radial_velocity = (r0 * std::sqrt(h0 / h_next) - gauge.radius()) / dt;
    }
    engine->Step();
    ++step;
    result.shear_steps = step;
    const double now = (h0 - gauge.height()) / h0;
    if (now >= next_output - 1e-12 || now >= options.axial_strain_end - 1e-12) {
      const CurvePoint c = record(step);
      next_output += options.output_interval;
      if (!Finite(c.deviator) || !Finite(c.radial_stress)) {
        return finish(TriaxialStatus::kUnstable,
                      "non-finite stress at axial strain " + FormatValue(now));
      }
    }
    if (step % kObserverInterval == 0) {
      const double q = result.curve.back().deviator;
      const double fraction = std::min(1.0, static_cast<double>(step) / total_steps);
      if (!notify("shearing", step, now, q, fraction)) {
        record(step);
        return finish(TriaxialStatus::kStopped,
                      "stopped at axial strain " + FormatValue(now) + " on request");
      }
    }
  }
  return finish(TriaxialStatus::kCompleted, "completed");
}

}  // namespace triaxcal::kernel
