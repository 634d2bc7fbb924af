#include "kernel/protocol/triaxial_test.h"

#include <omp.h>

#include <algorithm>
#include <cmath>

#include "kernel/core/constants.h"
#include "kernel/core/error.h"
#include "kernel/measure/measurements.h"
#include "kernel/measure/stability.h"
#include "kernel/wall/servo.h"

namespace triaxcal::kernel {
namespace {

constexpr long kObserverInterval = 250;  // steps between observer calls during shearing

bool Finite(double v) { return std::isfinite(v); }

}  // namespace

TriaxialStatus TriaxialStatusOf(PreparationStatus status) {
  switch (status) {
    case PreparationStatus::kReady: return TriaxialStatus::kCompleted;
    case PreparationStatus::kUnreachablePorosity: return TriaxialStatus::kUnreachablePorosity;
    case PreparationStatus::kNotConverged: return TriaxialStatus::kServoDidNotConverge;
    case PreparationStatus::kStopped: return TriaxialStatus::kStopped;
    case PreparationStatus::kUnstable: return TriaxialStatus::kUnstable;
  }
  return TriaxialStatus::kUnstable;  // not reached
}

std::string TriaxialStatusName(TriaxialStatus status) {
  switch (status) {
    case TriaxialStatus::kCompleted: return "completed";
    case TriaxialStatus::kStopped: return "stopped";
    case TriaxialStatus::kUnreachablePorosity: return "unreachable_porosity";
    case TriaxialStatus::kServoDidNotConverge: return "servo_did_not_converge";
    case TriaxialStatus::kUnstable: return "unstable";
    case TriaxialStatus::kTimedOut:
      return "timed_out";
  }
  return "unknown";
}

void TriaxialOptions::Validate() const {
  sample.Validate();
  engine.Validate();
  contact.Validate();
  // Above the margin the first check would refuse the step it sets.
  RequireInRange("engine.time_step_limit_fraction", time_step_limit_fraction, 0.0,
                 kStabilityMargin);
  if (time_step_limit_fraction > 0.0 && engine.time_step > 0.0) {
    throw ConfigError("engine.time_step_limit_fraction = " + FormatValue(time_step_limit_fraction) +
                      " and a fixed engine.time_step both choose the time step: set one");
  }
  RequireNonNegative("bond_gap", bond_gap);
  RequirePositive("wall.normal_stiffness", wall_contact.normal_stiffness);
  RequirePositive("wall.shear_stiffness", wall_contact.shear_stiffness);
  RequireNonNegative("wall.friction", wall_contact.friction);
  RequirePositive("confining_stress", confining_stress);
  RequireInRange("axial_strain_end", axial_strain_end, 1e-6, 0.5);
  RequireNonNegative("axial_strain_rate", axial_strain_rate);
  RequireInRange("start_ramp_strain", start_ramp_strain, 0.0, 0.05);
  if (axial_strain_rate == 0.0) RequireInRange("inertial_number", inertial_number, 1e-7, 0.1);
  servo.Validate();
  RequirePositive("measurement_radius", measurement_radius);
  RequireInRange("output_interval", output_interval, 1e-6, 0.1);
}

TriaxialResult RunTriaxialTest(const TriaxialOptions& options, const TriaxialObserver& observer) {
  options.Validate();
  TriaxialResult result;
  const double start = omp_get_wtime();
  double shear_start_time_s = -1.0;  // set when shearing starts
  const double sigma_c = options.confining_stress;

  int preparation_attempt = 0;
  double preparation_friction = 0.0;
  auto progress = [&](const char* stage, long step, double strain, double deviator,
                      double fraction) {
    if (!observer) return true;
    TriaxialProgress p;
    p.stage = stage;
    p.preparation_attempt = preparation_attempt;
    p.preparation_friction = preparation_friction;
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
    if (result.stability_checks > 0 && result.time_step > 0.0) {
      result.time_step_limit =
          std::min(result.critical_time_step, kStabilityMargin * result.stability_limit);
      result.time_step_over_limit = result.time_step / result.time_step_limit;
    }
    result.wall_time_s = omp_get_wtime() - start;
    if (shear_start_time_s >= 0.0) result.shear_wall_time_s = omp_get_wtime() - shear_start_time_s;
    const double steps = static_cast<double>(result.generation_steps +
                                             result.consolidation_steps + result.shear_steps);
    result.particle_steps_per_s =
        result.wall_time_s > 0 ? result.particles * steps / result.wall_time_s : 0.0;
    return result;
  };

  // 1. A consolidated packing at the target porosity, prepared here or given.
  std::shared_ptr<const Packing> packing = options.packing;
  if (!packing) {
    long prepared_steps = 0;
    PreparationStart start = options.preparation_start;
    start.on_attempt = [&](int attempt, double friction) {
      preparation_attempt = attempt;
      preparation_friction = friction;
      if (options.preparation_start.on_attempt) {
        options.preparation_start.on_attempt(attempt, friction);
      }
    };
    const PreparedSample prepared =
        PrepareSample(options.sample, options.engine, options.contact.linear, options.wall_contact,
                      sigma_c, options.servo, start,
                      [&]() { return progress("preparation", ++prepared_steps, 0.0, 0.0, 0.0); });
    result.preparation_attempts = prepared.attempts;
    result.generation_steps = prepared.total_steps;
    if (prepared.status != PreparationStatus::kReady) {
      // The porosity and stop messages name their cause already.
      const TriaxialStatus status = TriaxialStatusOf(prepared.status);
      const bool self_explained =
          status == TriaxialStatus::kUnreachablePorosity || status == TriaxialStatus::kStopped;
      return finish(status, self_explained ? prepared.message : "preparation: " + prepared.message);
    }
    packing = std::make_shared<const Packing>(prepared.packing);
    if (options.on_prepared) options.on_prepared(*packing);
  }
  result.porosity_generated = packing->porosity_generated;
  result.generation_friction = packing->generation_friction;
  result.preparation_method = packing->method;
  result.particles = static_cast<long>(packing->radii.size());

  result.preparation_wall_time_s = omp_get_wtime() - start;
  // 2. Isotropic consolidation with the model's own contacts (bonds come after).
  ContactModel unbonded = options.contact;
  unbonded.bond = BondStrength();
  std::unique_ptr<Engine> engine =
      BuildEngineFromPacking(*packing, options.engine, unbonded, options.wall_contact);
  if (options.time_step_limit_fraction > 0.0) {
    engine->RefreshContactList();
    const NetworkStability network = NetworkStabilityLimit(*engine);
    if (std::isfinite(network.limit_s)) {
      engine->SetTimeStep(
          std::min(options.time_step_limit_fraction * network.limit_s, engine->CriticalTimeStep()));
    }
  }
  result.time_step = engine->time_step();
  result.critical_time_step = engine->CriticalTimeStep();
  if (options.porosity_from_packing) {
    // Measured as every other porosity, the overlaps' volume subtracted (which a file's reader,
    // without contacts, cannot).
    engine->RefreshContactList();
    result.porosity_generated = SamplePorosity(*engine);
  }
  SampleGauge gauge(engine.get());
  double diameter_sum = 0.0;
  for (double r : engine->particles().radius) diameter_sum += 2.0 * r;
  const double d_mean = diameter_sum / std::max<std::size_t>(1, engine->particles().size());
  const double rho = options.sample.particle_density;
  const double max_speed = ServoMaxSpeed(*engine, options.servo, sigma_c, options.wall_contact);
  const ConsolidationOutcome consolidated = ConsolidateIsotropically(
      engine.get(), sigma_c, options.servo, max_speed,
      [&](long s) { return progress("consolidation", s, 0.0, 0.0, 0.0); });
  result.consolidation_steps = consolidated.steps;
  result.consolidation_wall_time_s = omp_get_wtime() - start - result.preparation_wall_time_s;
  switch (consolidated.status) {
    case ConsolidationStatus::kConverged: break;
    case ConsolidationStatus::kNotConverged:
      return finish(TriaxialStatus::kServoDidNotConverge, consolidated.message);
    case ConsolidationStatus::kStopped:
      return finish(TriaxialStatus::kStopped, consolidated.message);
    case ConsolidationStatus::kUnstable:
      return finish(TriaxialStatus::kUnstable, consolidated.message);
  }
  result.porosity_consolidated = SamplePorosity(*engine);
  if (!options.porosity_from_packing) result.porosity_target = options.sample.porosity;
  result.confining_stress_consolidated = gauge.radial_stress();
  result.structure = MeasurePackingStructure(*engine);
  // The preparation held the porosity to the tolerance with these very contacts; rebuilt (shear
  // springs restored, velocities not), the packing may settle a little further here. Out of
  // tolerance, the test would not be the one asked for: it is refused, never run at another
  // density.
  const bool porosity_held =
      options.sample.auto_generation_friction && !options.porosity_from_packing;
  if (porosity_held) result.porosity_tolerance = options.sample.porosity_tolerance;
  if (porosity_held && std::fabs(result.porosity_consolidated - options.sample.porosity) >
                           options.sample.porosity_tolerance) {
    return finish(TriaxialStatus::kUnreachablePorosity,
                  "sample.porosity = " + FormatValue(options.sample.porosity) +
                      ": consolidated with the model's contacts the prepared packing settles at " +
                      FormatMeasured(result.porosity_consolidated, 5) +
                      ", outside sample.porosity_tolerance = " +
                      FormatValue(options.sample.porosity_tolerance));
  }

  // 3. Bonds at contacts within the gap, on the consolidated packing.
  engine->set_contact_model(options.contact);
  if (options.contact.bond.tensile > 0.0 || options.contact.bond.shear > 0.0) {
    result.bonds_installed = engine->InstallBonds(options.bond_gap);
  }
  if (options.on_consolidated) {
    Packing consolidated_packing = PackingFromEngine(*engine, packing->particle_density);
    consolidated_packing.generation_friction = packing->generation_friction;
    consolidated_packing.confining_stress = sigma_c;
    consolidated_packing.porosity_generated = packing->porosity_generated;
    consolidated_packing.generation_steps = packing->generation_steps;
    consolidated_packing.consolidation_steps = consolidated.steps;
    options.on_consolidated(consolidated_packing);
  }

  // 4. Shearing.
  shear_start_time_s = omp_get_wtime();
  const double rate = options.axial_strain_rate > 0.0
                          ? options.axial_strain_rate
                          : options.inertial_number * std::sqrt(sigma_c / rho) / d_mean;
  result.axial_strain_rate = rate;
  const double h0 = gauge.height(), r0 = gauge.radius(), v0 = gauge.volume();
  const double platen_speed = 0.5 * rate * h0;
  // The platens accelerate linearly over the steps that would cover start_ramp_strain at full
  // speed: a sudden start sends a stress wave through the sample that shows in the first
  // percent of the curve (and in E50).
  const long ramp_steps = std::max<long>(
      1, std::lround(options.start_ramp_strain / (rate * engine->time_step())));
  auto set_platen_speed = [&](long step) {
    const double speed = platen_speed * std::min(1.0, static_cast<double>(step + 1) / ramp_steps);
    gauge.top().velocity = gauge.top().normal * speed;
    gauge.bottom().velocity = gauge.bottom().normal * speed;
    return speed;
  };
  const double sigma_r0 = result.confining_stress_consolidated;
  const double dt = engine->time_step();
  const long total_steps = static_cast<long>(std::ceil(options.axial_strain_end * h0 /
                                                       (2.0 * platen_speed * dt)));
  const double inscribed = std::min(r0, 0.5 * h0);
  const double sphere_radius = std::min(options.measurement_radius, inscribed);
  // The wall layer (a few diameters) is looser and ordered: a measurement sphere reaching into
  // it reads the layer, not the sample (the paper's 17 mm sphere comes within ~2.6 mm, about
  // one diameter, of the 19.55 mm lateral wall).
  const double wall_clearance = inscribed - sphere_radius;
  constexpr double kWallLayerDiameters = 3.0;
  if (wall_clearance < kWallLayerDiameters * d_mean) {
    result.warnings.push_back(
        "the measurement sphere (radius " + FormatMeasured(sphere_radius * 1e3, 3) +
        " mm) comes within " + FormatMeasured(wall_clearance * 1e3, 3) + " mm (" +
        FormatMeasured(wall_clearance / d_mean, 2) +
        " mean diameters) of a wall: its coordination number includes the wall layer; " +
        (inscribed > kWallLayerDiameters * d_mean
             ? "a radius of at most " +
                   FormatMeasured((inscribed - kWallLayerDiameters * d_mean) * 1e3, 3) +
                   " mm keeps it " + FormatMeasured(kWallLayerDiameters) + " diameters clear"
             : "the sample is too small for any sphere to stay " +
                   FormatMeasured(kWallLayerDiameters) + " diameters clear"));
  }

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
    const BondLoads bonds = LargestBondLoads(*engine);
    c.bonds_intact = bonds.intact;
    c.bond_max_tension = bonds.max_tension;
    c.bond_max_shear = bonds.max_shear;
    c.bonds_broken_tensile = engine->bond_breaks().tensile;
    c.bonds_broken_shear = engine->bond_breaks().shear;
    c.inertial_number =
        c.mean_effective > 0.0 ? rate * d_mean / std::sqrt(c.mean_effective / rho) : INFINITY;
    c.force_ratio = UnbalancedForceRatio(*engine);
    result.curve.push_back(c);
    return c;
  };
  record(0);
  // Snapshots: displacements count from the start of shearing.
  const std::vector<Vec3> shear_start = PositionsById(*engine);
  std::size_t next_snapshot = 0;
  auto snapshot_due = [&](double strain) {
    return options.on_snapshot && next_snapshot < options.snapshot_strains.size() &&
           strain >= options.snapshot_strains[next_snapshot] - 1e-12;
  };
  auto take_snapshots = [&](double strain) {
    while (snapshot_due(strain)) {
      FieldSnapshot snapshot = CaptureFields(*engine, shear_start, strain);
      snapshot.bottom_z = gauge.bottom().point.z;
      snapshot.top_z = gauge.top().point.z;
      snapshot.lateral_radius = gauge.radius();
      options.on_snapshot(snapshot);
      ++next_snapshot;
    }
  };
  take_snapshots(0.0);
  double next_output = options.output_interval;
  // The shear checks: the smallest limit met and the step against it go into the result.
  double checked_strain = 0.0;
  auto check_stability = [&]() {
    const NetworkStability network = NetworkStabilityLimit(*engine);
    result.stability_limit = result.stability_checks == 0
                                 ? network.limit_s
                                 : std::min(result.stability_limit, network.limit_s);
    ++result.stability_checks;
    return UnstableStepMessage(*engine, network, "shearing");
  };
  long step = 0;
  while (true) {
    const double strain = (h0 - gauge.height()) / h0;
    if (strain >= options.axial_strain_end - 1e-12) break;
    const double speed = set_platen_speed(step);
    if (options.drainage == Drainage::kDrained) {
      gauge.ServoLateral(sigma_c, options.servo, max_speed);
    } else {
      // Constant volume: choose the radius after this step so that pi R^2 H stays V0.
      const double h_next = gauge.height() - 2.0 * speed * dt;
      gauge.lateral().radial_velocity = (r0 * std::sqrt(h0 / h_next) - gauge.radius()) / dt;
    }
    engine->Step();
    ++step;
    result.shear_steps = step;
    const double now = (h0 - gauge.height()) / h0;
    take_snapshots(now);
    if (now >= next_output - 1e-12 || now >= options.axial_strain_end - 1e-12) {
      const CurvePoint c = record(step);
      next_output += options.output_interval;
      if (!Finite(c.deviator) || !Finite(c.radial_stress)) {
        return finish(TriaxialStatus::kUnstable,
                      "non-finite stress at axial strain " + FormatValue(now));
      }
    }
    // The first shear step checks the network with its bonds, which count as springs; then
    // every kStabilityCheckStrain of strain (stability.h: the network changes with the strain).
    if (step == 1 || now - checked_strain >= kStabilityCheckStrain) {
      checked_strain = now;
      const std::string unstable = check_stability();
      if (!unstable.empty()) return finish(TriaxialStatus::kUnstable, unstable);
    }
    if (step % kObserverInterval == 0) {
      const double q = result.curve.back().deviator;
      const double fraction = std::min(1.0, static_cast<double>(step) / total_steps);
      if (!progress("shearing", step, now, q, fraction)) {
        record(step);
        return finish(TriaxialStatus::kStopped,
                      "stopped at axial strain " + FormatValue(now) + " on request");
      }
    }
  }
  const std::string unstable = check_stability();
  if (!unstable.empty()) return finish(TriaxialStatus::kUnstable, unstable);
  return finish(TriaxialStatus::kCompleted, "completed");
}

}  // namespace triaxcal::kernel
