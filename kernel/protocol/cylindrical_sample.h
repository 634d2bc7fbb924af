// A cylindrical specimen of spheres between two platens, built by radius expansion
// (docs/paper_facts.md, "The PFC3D model"): the walls stand at the specimen's size, the number of
// spheres is the one that fills the cylinder's volume to the target porosity, the spheres are
// placed small on a jittered lattice and grown to their final radii while the engine cycles.
// Friction during growth (`generation_friction`) sets how loose the packing may jam.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "kernel/engine.h"

namespace triaxcal::kernel {

// How the spheres are brought into a packing (kernel/protocol/sample_methods.h):
//   kRadiusExpansion  small spheres on a jittered lattice filling the vessel, grown to size at
//                     fixed walls; the friction during growth sets the density;
//   kCompaction       a loose non-overlapping cloud in an enlarged vessel, compacted by the
//                     servo walls at a reduced friction (as LIGGGHTS and YADE users do);
//   kDistribute       PFC's `ball distribute`: spheres at random in the vessel at the nominal
//                     porosity, overlaps allowed, relaxed at fixed walls; the porosity given is
//                     nominal, the consolidated one is whatever the relaxed packing reaches.
enum class PreparationMethod { kRadiusExpansion, kCompaction, kDistribute };
std::string PreparationMethodName(PreparationMethod method);
// The friction that controls the density of a method's packings, as the job file names it.
std::string PreparationFrictionName(PreparationMethod method);

struct SampleOptions {
  PreparationMethod method = PreparationMethod::kCompaction;
  // Specimen size, m (paper: 39.1 mm x 80 mm).
  double diameter = 39.1e-3;
  double height = 80e-3;
  // Sphere radii uniform in [radius_min, radius_max], m (paper: 0.85-1.41 mm).
  double radius_min = 0.85e-3;
  double radius_max = 1.41e-3;
  // Particle density, kg/m^3 (assumed Gs = 2.70, docs/paper_facts.md).
  double particle_density = 2700.0;
  // Target porosity of the cylinder between the platens (-).
  double porosity = 0.40;
  std::uint64_t seed = 1;
  // Friction during growth and the first consolidation: higher friction jams looser, so it
  // sets the density (kernel/protocol/sample_preparation.h). With auto_generation_friction the
  // preparation searches for the friction that gives the target porosity after consolidation;
  // otherwise generation_friction is used as given.
  bool auto_generation_friction = true;
  double generation_friction = 0.3;
  // Largest friction the search tries; with it the generator reaches its loosest packings.
  double max_generation_friction = 1.0;
  // Whether the search may prepare with more friction than the model's (up to
  // max_generation_friction). Such a packing partly collapses when the model's friction takes
  // over in the second consolidation, which is why its porosity is measured after it; with
  // rolling resistance it stays looser than one prepared at the model's friction (KFS's power
  // law, 20 x 40 mm at 300 kPa: 0.4550 at the model's 0.3345, 0.4583 prepared at 1.0; a small
  // linear sample gained nothing). Off, the model's friction bounds the loosest packing, as in
  // jobs made before the choice.
  bool generation_friction_above_model = false;
  // The search accepts a consolidated porosity within this of the target (the sheared
  // sample's check is 0.005). Tight, because the response follows the porosity: on the paper's
  // sample at 0.404 and 100 kPa the peak falls ~1.6 % per 0.001 of porosity, and over 8 packing
  // seeds a tolerance of 0.003 left a porosity spread (SD) of 0.0010 and a peak spread of 1.5 %,
  // 0.0005 left 0.0003 and 0.4 % for ~25 % more preparation (docs/how_the_defaults_were_chosen.md).
  double porosity_tolerance = 0.0005;
  // The compaction's shared start (kernel/protocol/sample_preparation.h) is made with these
  // contacts, N/m, kn/ks and friction: fixed, so that it does not depend on the contacts a
  // calibration varies (common random numbers). The packing itself is made with the model's.
  double approach_normal_stiffness = 6e4;
  double approach_stiffness_ratio = 1.33;
  double approach_friction = 0.3;
  // Steps over which radii grow to full size, and the most settling steps after that. With the
  // walls following (growth_wall_stress), a slow growth lets them keep up: on the paper-size
  // sample (n 0.396, 100 kPa) the core was 0.0204 denser than the whole sample after 4,000
  // steps, 0.0155 after 12,000 and 0.0165 after 20,000.
  long growth_steps = 12000;
  // Radius expansion: > 0, the walls follow the growth, servo-controlled to this stress (Pa),
  // so that they press the outer spheres into a wall layer as dense as a servo-compacted
  // sample's; 0, they stand fixed at the specimen's size (the classical method: its wall layer
  // stays loose). The preparation sets it to the confining stress.
  double growth_wall_stress = 0.0;
  long max_settle_steps = 2000;
  // Settled when the unbalanced-force ratio falls below this.
  double settle_force_ratio = 0.01;
  // kCompaction: the cloud's porosity in the enlarged vessel before the walls compact it (the
  // vessel is the specimen scaled alike in all three directions, so compaction is isotropic).
  double cloud_porosity = 0.65;
  // kDistribute: relaxation at fixed walls, velocities zeroed every calm_interval steps (PFC's
  // `calm`), for at most relax_steps or until the largest overlap is below
  // relax_overlap_fraction of the smallest radius.
  long relax_steps = 20000;
  long calm_interval = 10;
  double relax_overlap_fraction = 0.05;

  void Validate() const;
};

// Indices of the walls in the engine the sample is built in.
struct SampleWalls {
  int bottom = 0;   // plane, normal +z, at z = 0
  int top = 1;      // plane, normal -z, at z = height
  int lateral = 0;  // cylinder, axis z through (0, 0)
};

struct SampleReport {
  long particles = 0;
  double porosity = 0.0;  // 1 - solid volume / cylinder volume, after settling
  long growth_steps = 0;
  long settle_steps = 0;
  double contacts_per_particle = 0.0;
  double force_ratio = 0.0;
};

// Number of spheres and their radii for a target porosity: radii are drawn from `seed` until
// the next sphere would overfill the solid volume (1 - porosity) * cylinder volume.
std::vector<double> DrawSampleRadii(const SampleOptions& options);

// Builds the sample in a new engine: platens (square, side 2 x diameter, docs/paper_facts.md) and a
// lateral cylinder, each with the given wall contact parameters.
std::unique_ptr<Engine> BuildCylindricalSample(const SampleOptions& options,
                                               const EngineOptions& engine_options,
                                               const ContactModel& model,
                                               const LinearContactParams& wall_contact,
                                               SampleReport* report);

// Adds the platens (square, side 2 x diameter, frictionless in the paper) and the lateral
// cylinder of radius `radius` (m) around the z axis; platens at bottom_z and top_z (m).
SampleWalls AddSampleWalls(double radius, double bottom_z, double top_z,
                           const LinearContactParams& wall_contact, Engine* engine);

// Porosity of the space between the platens inside the lateral cylinder: 1 - the space the solid
// takes there (the spheres' volume less their overlaps with each other and with the walls,
// OverlapVolume) / the space's volume.
double SamplePorosity(const Engine& engine, const SampleWalls& walls = SampleWalls());

}  // namespace triaxcal::kernel
