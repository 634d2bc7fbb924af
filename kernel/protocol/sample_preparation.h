// A consolidated sample at a target porosity, ready for shearing: the spheres and the walls after
// radius expansion and isotropic consolidation to the confining stress. Made once per
// (sample options, confining stress, seed) and reusable (a calibration shears the same packing
// with every candidate parameter set: common random numbers; kernel/state/packing_io.h stores it).
//
// Density control. The porosity a packing jams at depends on the friction during growth
// (frictionless spheres of this size range jam near 0.37; mu = 0.3 near 0.42). With
// SampleOptions::auto_generation_friction the preparation searches for the generation friction
// whose consolidated porosity is within porosity_tolerance of the target (secant steps inside a
// bracket, a few generations), and refuses a target outside what friction 0 ... max reaches.
#pragma once

#include <functional>
#include <memory>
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
  double cylinder_radius = 0.0;  // m
  double bottom_z = 0.0, top_z = 0.0;  // platen positions, m
  // How it was made: the preparation method's name (PreparationMethodName) or where it was
  // read from, and the friction that controlled its density.
  std::string method;
  double generation_friction = 0.0;
  double confining_stress = 0.0;  // Pa
  double porosity = 0.0;          // after consolidation
  double porosity_generated = 0.0;  // when growth ended, before consolidation
  long generation_steps = 0;
  long consolidation_steps = 0;
};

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

// Makes the packing. `wall` gives the walls' friction (their stiffness during preparation is the
// generation stiffness). `keep_going` (may be empty) is asked every few hundred steps.
PreparedSample PrepareSample(const SampleOptions& sample, const EngineOptions& engine_options,
                             const LinearContactParams& wall, double confining_stress,
                             const ServoOptions& servo, const std::function<bool()>& keep_going);

// An engine holding a packing, with the given contact model and walls (platens square of side
// 2 x diameter, as in BuildCylindricalSample), particles at rest.
std::unique_ptr<Engine> BuildEngineFromPacking(const Packing& packing,
                                               const EngineOptions& engine_options,
                                               const ContactModel& model,
                                               const LinearContactParams& wall);

// The packing an engine holds now (walls as in SampleWalls).
Packing PackingFromEngine(const Engine& engine, double particle_density);

}  // namespace triaxcal::kernel
