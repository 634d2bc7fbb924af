// Mesoscale fields of one moment (docs/paper_facts.md: velocity field and contact-force chains at
// 0, 5, 10, 15 % axial strain): every particle's state and every force-carrying contact, SI units,
// by stable particle id.
#pragma once

#include <cstdint>
#include <vector>

#include "kernel/core/vec3.h"
#include "kernel/engine.h"

namespace triaxcal::kernel {

struct ParticleField {
  std::int32_t id = 0;
  Vec3 position;      // m
  double radius = 0;  // m
  Vec3 velocity;      // m/s
  Vec3 displacement;  // since the reference (start of shearing), m
};

struct ContactField {
  std::int32_t id1 = 0, id2 = 0;
  Vec3 center1, center2;      // m
  double normal_force = 0.0;  // N, compression positive (a bond in tension is negative)
  double shear_force = 0.0;   // magnitude, N
  bool bonded = false;
};

struct FieldSnapshot {
  double axial_strain = 0.0;  // fraction
  // The walls then, m (set by the triaxial test, which knows which walls are the sample's).
  double bottom_z = 0.0, top_z = 0.0, lateral_radius = 0.0;
  std::vector<ParticleField> particles;  // in id order
  std::vector<ContactField> contacts;    // force-carrying particle-particle contacts
};

// Reference positions by stable id (for displacements).
std::vector<Vec3> PositionsById(const Engine& engine);

// The fields now. `reference_by_id` holds positions by id (empty: zero displacements).
FieldSnapshot CaptureFields(const Engine& engine, const std::vector<Vec3>& reference_by_id,
                            double axial_strain);

}  // namespace triaxcal::kernel
