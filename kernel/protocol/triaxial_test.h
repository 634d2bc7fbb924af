// The consolidated triaxial test on a cylindrical sample (docs/paper_facts.md, "The PFC3D model"):
//   1. sample generation to a target porosity (kernel/protocol/cylindrical_sample.h);
//   2. optional contact bonds at contacts within a gap;
//   3. isotropic consolidation: all three walls servo-controlled to the confining stress (eq. 1);
//   4. shearing: both platens approach at equal speed to the target axial strain, drained (the
//      lateral wall keeps the confining stress by servo) or undrained (constant volume: the
//      lateral radius follows the platens; excess pore pressure = confining stress at the end of
//      consolidation minus the current effective radial stress).
// Stresses come from wall forces over current wall areas, strains from current wall positions.
// Everything here is SI; the command layer converts to kPa, mm and % for users.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "kernel/engine.h"
#include "kernel/measure/fields.h"
#include "kernel/measure/packing_structure.h"
#include "kernel/protocol/consolidation.h"
#include "kernel/protocol/cylindrical_sample.h"
#include "kernel/protocol/sample_preparation.h"

namespace triaxcal::kernel {

enum class Drainage { kDrained, kUndrained };

struct TriaxialOptions {
  SampleOptions sample;
  // A prepared packing to shear instead of preparing one from `sample` (a sweep shares one among
  // points alike in everything the preparation reads). Must have been prepared from `sample` at
  // this confining stress with these contacts (kernel::PrepareSample).
  std::shared_ptr<const Packing> packing;
  // Without `packing`: what earlier preparations of this sample hand the preparation (a
  // calibration's candidates share one compaction start per condition).
  PreparationStart preparation_start;
  // `packing` was read from a file (kernel/state/packing_formats.h): its porosity is the
  // sample's, so the consolidated porosity is reported, not held to sample.porosity.
  bool porosity_from_packing = false;
  EngineOptions engine;
  // > 0: after the engine is built on the prepared packing, its time step is this fraction of
  // the contact network's stability limit there (kernel/measure/stability.h) instead of
  // engine.time_step_safety x Engine::CriticalTimeStep() (which the preparation keeps using);
  // the checks during the test refuse a step the contacts outgrow. 0 = off; at most
  // kStabilityMargin (0.9), above which the first check would refuse it.
  double time_step_limit_fraction = 0.0;
  // Particle-particle contacts (kn, ks, friction, dashpots) and bond strengths; bond strength 0
  // means no bonds.
  ContactModel contact;
  // Bonds are installed after consolidation at contacts whose gap is at most this, m.
  double bond_gap = 0.0;
  // Wall contacts; PFC's walls take the balls' stiffness, and the paper's walls are frictionless.
  LinearContactParams wall_contact{6e4, 6e4 / 1.33, 0.0, 0.0, 0.0};
  Drainage drainage = Drainage::kDrained;
  // Effective confining stress, Pa.
  double confining_stress = 100e3;
  // Shearing ends at this axial strain (fraction; 0.15 = 15 %).
  double axial_strain_end = 0.15;
  // Shearing speed from the inertial number I = strain_rate * d_mean / sqrt(p / rho), with
  // p the confining stress (docs/paper_facts.md, "Scale"). Used unless axial_strain_rate > 0.
  // 1.25e-4 is quasi-static: on the paper-size sample (n 0.396, 100 kPa, compaction) the peak
  // was 145.9 / 138.1 / 132.5 / 130.3 / 129.1 kPa at I = 1e-3 / 5e-4 / 2.5e-4 / 1.25e-4 /
  // 6.25e-5, so halving it from here moves the peak by 0.9 % (from 1e-3, the earlier default,
  // by 5.4 %); E50 stays within 0.1 % (docs/how_the_defaults_were_chosen.md, "Loading rate").
  double inertial_number = 1.25e-4;
  // Explicit axial strain rate, 1/s; 0 = derive from inertial_number.
  double axial_strain_rate = 0.0;
  // The platens reach full speed over the time full speed would need for this strain (fraction).
  double start_ramp_strain = 0.002;
  ServoOptions servo;
  // Coordination number sphere at the sample centre, radius m (paper: 17 mm).
  double measurement_radius = 17e-3;
  // A curve row every this much axial strain (fraction).
  double output_interval = 0.001;
  // Field snapshots at these axial strains (fractions, ascending; docs/paper_facts.md: 0, 5, 10, 15
  // %), handed to on_snapshot as they are reached. Empty: none.
  std::vector<double> snapshot_strains;
  std::function<void(const FieldSnapshot&)> on_snapshot;
  // Called once with the packing just before shearing starts (after consolidation and bonds;
  // walls and porosity as then, confining_stress the target), e.g. to write it out. Empty: none.
  std::function<void(const Packing&)> on_consolidated;
  // Handed the packing the preparation made, before this test's consolidation (not called when
  // `packing` is given): a later test with other contacts can start from it. Empty: none.
  std::function<void(const Packing&)> on_prepared;

  void Validate() const;
};

// One row of the stress-strain curve, SI and fractions (compression positive).
struct CurvePoint {
  long step = 0;
  double axial_strain = 0.0;
  double axial_stress = 0.0;         // effective, Pa
  double radial_stress = 0.0;        // effective, Pa
  double deviator = 0.0;             // Pa
  double mean_effective = 0.0;       // (sigma_a + 2 sigma_r) / 3, Pa
  double volumetric_strain = 0.0;    // (V0 - V) / V0
  double excess_pore_pressure = 0.0; // Pa; 0 when drained
  double coordination_number = 0.0;  // in the measurement sphere
  double porosity = 0.0;             // of the whole sample
  long bonds_intact = 0;
  long bonds_broken_tensile = 0;
  long bonds_broken_shear = 0;
  double bond_max_tension = 0.0;     // N, the largest pull on an intact bond (LargestBondLoads)
  double bond_max_shear = 0.0;       // N, the largest shear force on an intact bond
  double inertial_number = 0.0;      // with the current mean effective stress
  double force_ratio = 0.0;          // unbalanced-force ratio
};

enum class TriaxialStatus {
  kCompleted,
  kStopped,  // the observer asked to stop (e.g. Ctrl-C)
  kUnreachablePorosity,
  kServoDidNotConverge,
  kUnstable,  // NaN or runaway overlaps
  kTimedOut,  // still running at its caller's time limit (the observer stopped it)
};
std::string TriaxialStatusName(TriaxialStatus status);
// The test status a failed (or stopped) sample preparation ends a test with; kCompleted for
// kReady. One mapping for the test itself and for callers that prepare packings apart.
TriaxialStatus TriaxialStatusOf(PreparationStatus status);

// What the observer sees while the test runs.
struct TriaxialProgress {
  std::string stage;        // "generation", "consolidation", "shearing"
  long step = 0;            // within the stage
  double axial_strain = 0.0;
  double target_strain = 0.0;
  double deviator = 0.0;    // Pa
  double fraction_done = 0.0;  // of the whole test, for an ETA
  // Stage "preparation": the density search's attempt under way (1, 2, ...) and its
  // preparation friction; 0 before the first (the compaction's shared start).
  int preparation_attempt = 0;
  double preparation_friction = 0.0;
};

struct TriaxialResult {
  TriaxialStatus status = TriaxialStatus::kStopped;
  std::string message = "RunTriaxialTest was not called.";
  long particles = 0;
  double porosity_generated = 0.0;
  double porosity_consolidated = 0.0;
  // The porosity the sample was prepared for (0 for a packing from a file) and the largest
  // distance from it the run accepted (SampleOptions::porosity_tolerance; 0 when the porosity
  // was not held: a packing from a file or a fixed preparation friction).
  double porosity_target = 0.0;
  double porosity_tolerance = 0.0;
  // What the user should know about how to read the results (e.g. the measurement sphere in
  // the wall layer); the run's outputs repeat them.
  std::vector<std::string> warnings;
  double generation_friction = 0.0;
  std::string preparation_method;  // Packing::method
  // Friction / consolidated porosity of each preparation attempt (the density search).
  std::vector<PreparationAttempt> preparation_attempts;
  long generation_steps = 0;  // all preparation steps (growth, settling, first consolidation)
  long consolidation_steps = 0;
  long shear_steps = 0;
  long bonds_installed = 0;
  double time_step = 0.0;                 // s
  // The engine's one-contact estimate on the consolidation engine (Engine::CriticalTimeStep), s.
  double critical_time_step = 0.0;
  // The contact network's stability limit 2 / omega_max (kernel/measure/stability.h), the
  // smallest of those checked while shearing (first step, every kStabilityCheckStrain of axial
  // strain, last; an unstable run's last check included), s; 0 if shearing did not start.
  double stability_limit = 0.0;
  int stability_checks = 0;
  // The largest step these checks accept, s: the smaller of critical_time_step and
  // kStabilityMargin x stability_limit; and time_step over it (<= 1 in a completed run, > 1
  // where a check ended the run). Both 0 if shearing did not start.
  double time_step_limit = 0.0;
  double time_step_over_limit = 0.0;
  double axial_strain_rate = 0.0;         // 1/s
  double confining_stress_consolidated = 0.0;  // mean radial stress at the end of consolidation
  // The consolidated sample's homogeneity and fabric, just before shearing.
  PackingStructure structure;
  std::vector<CurvePoint> curve;
  double wall_time_s = 0.0;
  // Its parts, s: preparing the packing (0 when one was given), consolidating it with the
  // model's contacts, shearing (0 if shearing did not start).
  double preparation_wall_time_s = 0.0;
  double consolidation_wall_time_s = 0.0;
  double shear_wall_time_s = 0.0;
  // Particles x all steps (preparation, consolidation, shearing) / wall time.
  double particle_steps_per_s = 0.0;
};

// Observer: called every few hundred steps; return false to stop (status kStopped).
using TriaxialObserver = std::function<bool(const TriaxialProgress&)>;

TriaxialResult RunTriaxialTest(const TriaxialOptions& options,
                               const TriaxialObserver& observer = nullptr);

}  // namespace triaxcal::kernel
