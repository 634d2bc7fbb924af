// A consolidated sample at a target porosity, ready for shearing: the spheres and the walls after
// the preparation method (kernel/protocol/sample_methods.h) and isotropic consolidation to the
// confining stress, made with the model's own contact stiffness and consolidated with the
// model's own friction, so that the porosity is the one the test starts from whatever the
// contacts (a calibration prepares each candidate's packings with that candidate's contacts).
//
// Density control. The porosity a packing jams at depends on the friction during growth or
// compaction (frictionless spheres of this size range jam near 0.37; mu = 0.3 near 0.42) and on
// how far the contacts overlap under the confining stress (softer contacts, denser packing).
// With SampleOptions::auto_generation_friction the preparation searches for the preparation
// friction whose consolidated porosity is within porosity_tolerance of the target, starting
// from a model of both effects (PreparationPorosityModel) shifted onto what earlier attempts on
// this sample measured, and refuses a target outside what friction 0 ... the model's friction
// reaches (a packing prepared with more friction than the model's partly collapses when the
// model's friction takes over), or 0 ... max_generation_friction where
// SampleOptions::generation_friction_above_model allows more.
//
// The compaction method's first part, the cloud's flight until it is nearly dense (porosity
// target + kStartPorosityOffset), sets nothing the contacts decide: it is made once at fixed
// contacts (MakeCompactionStart) and every attempt, and every candidate of a calibration,
// compacts on from it (common random numbers; measured on the paper-size sample at 100 kPa:
// consolidated porosities within 0.001 of a compaction from the cloud at friction 0.1 and 0.3
// and kn 25-60 kN/m, in 40-45 % of the steps; the loosest packing, at friction 1, 0.436 instead
// of 0.441).
#pragma once

#include <cmath>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "kernel/engine.h"
#include "kernel/protocol/consolidation.h"
#include "kernel/protocol/cylindrical_sample.h"

namespace triaxcal::kernel {

struct Packing {
  std::vector<Vec3> positions;  // m
  std::vector<double> radii;    // m, by stable id
  double particle_density = 2700.0;
  double cylinder_radius = 0.0;        // m
  double bottom_z = 0.0, top_z = 0.0;  // platen positions, m
  // How it was made: the preparation method's name (PreparationMethodName) or where it was
  // read from, and the friction that controlled its density.
  std::string method;
  double generation_friction = 0.0;
  double confining_stress = 0.0;    // Pa
  double porosity = 0.0;            // after consolidation
  double porosity_generated = 0.0;  // when growth ended, before consolidation
  long generation_steps = 0;
  long consolidation_steps = 0;
  // The touching contacts' shear springs: an engine rebuilt from the packing starts with them
  // (rebuilt without them, a loose packing prepared near its friction limit settled by 0.0014
  // in porosity, out of tolerance). Not kept in packing files: a file's packing starts from
  // released tangential forces.
  std::vector<ShearSpring> shear_springs;
};

// How much denser than the target the compaction's shared start stands (kernel/protocol/
// sample_preparation.h): far enough above the loosest jammed packing (0.44) that no contact
// network has formed, near enough that most of the compaction's steps are saved.
constexpr double kStartPorosityOffset = 0.10;

// Whether two contact sets prepare alike: the law and its parameters, all a preparation reads
// of them (kernel::PrepareSample; not the dashpots, which it leaves out).
inline bool SamePreparationContacts(const LinearContactParams& a, const LinearContactParams& b) {
  return a.model == b.model && a.normal_stiffness == b.normal_stiffness &&
         a.shear_stiffness == b.shear_stiffness && a.friction == b.friction &&
         a.rolling_friction == b.rolling_friction &&
         a.rolling_stiffness_factor == b.rolling_stiffness_factor &&
         a.shear_modulus == b.shear_modulus && a.poisson_ratio == b.poisson_ratio &&
         a.normal_exponent == b.normal_exponent;
}

// One earlier preparation of the same sample that met its target: its contacts, the
// preparation friction it ended with and the porosity that gave.
struct EarlierPreparation {
  LinearContactParams contact;
  double friction = 0.0;
  double porosity = 0.0;
};

// What earlier preparations of the same sample (size, radii, seed, confining stress) hand a new
// one: the compaction's shared start and the shift of the porosity model they measured.
struct PreparationStart {
  // The cloud compacted to porosity target + kStartPorosityOffset at the approach contacts
  // (MakeCompactionStart). Null: the preparation makes its own.
  std::shared_ptr<const Packing> compaction_start;
  // Measured minus modelled porosity (PreparationPorosityModel) of an earlier preparation of
  // this sample. NaN: none; the search starts from the model itself.
  double porosity_shift = NAN;
  // The nearest earlier preparation with other contacts (a calibration's earlier candidate):
  // the search starts from its friction, moved by the model for the change of contacts, and
  // takes the model's shift from it instead of porosity_shift. The same contacts start from
  // its very friction, and so make its very packing again.
  std::optional<EarlierPreparation> earlier;
  // Told the number (1, 2, ...) and the preparation friction of each attempt of the density
  // search as it starts; may be empty. Only for progress reports: nothing prepared depends on it.
  std::function<void(int attempt, double friction)> on_attempt;
};

// The normal stiffness, N/m, the porosity model reads for `contact`: its secant at the force
// sigma d^2 a contact between grains of the mean diameter d (m) carries under the confining
// stress sigma (Pa): kn for the linear law (LinearContactParams::SecantNormalStiffness).
double ConfinedNormalStiffness(const LinearContactParams& contact, double confining_stress,
                               double mean_diameter);

// The model the density search inverts: the consolidated porosity of a method's packing prepared
// with friction `friction` at the confining stress `confining_stress` (Pa) with contacts of
// normal stiffness `normal_stiffness` (N/m) between spheres of mean diameter `mean_diameter` (m).
double PreparationPorosityModel(PreparationMethod method, double friction, double confining_stress,
                                double normal_stiffness, double mean_diameter);

enum class PreparationStatus { kReady, kUnreachablePorosity, kNotConverged, kStopped, kUnstable };

struct PreparationAttempt {
  double friction = 0.0;
  double porosity = 0.0;  // consolidated
};

struct PreparedSample {
  PreparationStatus status = PreparationStatus::kNotConverged;
  std::string message;
  Packing packing;
  std::vector<PreparationAttempt> attempts;
  long total_steps = 0;  // over all attempts
};

// Makes the packing with the particles' contact stiffness of `contact` (its friction is the
// one the packing is consolidated with at the end, the model's) and the walls' friction of
// `wall` (their stiffness while the packing is made is the particles'). `keep_going` (may be
// empty) is asked every few hundred steps.
PreparedSample PrepareSample(const SampleOptions& sample, const EngineOptions& engine_options,
                             const LinearContactParams& contact, const LinearContactParams& wall,
                             double confining_stress, const ServoOptions& servo,
                             const PreparationStart& start,
                             const std::function<bool()>& keep_going);

// The compaction method's shared start: the sample's loose cloud compacted by the servo walls at
// the approach contacts (SampleOptions::approach_normal_stiffness) until its porosity is below
// target + kStartPorosityOffset, then brought to rest. Status kReady, or kStopped.
PreparedSample MakeCompactionStart(const SampleOptions& sample, const EngineOptions& engine_options,
                                   const LinearContactParams& wall, double confining_stress,
                                   const ServoOptions& servo,
                                   const std::function<bool()>& keep_going);

// An engine holding a packing, with the given contact model and walls (platens square of side
// 2 x diameter, as in BuildCylindricalSample), particles at rest, shear springs restored.
std::unique_ptr<Engine> BuildEngineFromPacking(const Packing& packing,
                                               const EngineOptions& engine_options,
                                               const ContactModel& model,
                                               const LinearContactParams& wall);

// The packing an engine holds now (walls as in SampleWalls).
Packing PackingFromEngine(const Engine& engine, double particle_density);

}  // namespace triaxcal::kernel
