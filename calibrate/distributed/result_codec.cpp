#include "calibrate/distributed/result_codec.h"

#include "calibrate/distributed/byte_archive.h"

namespace triaxcal::calibrate::distributed {

// The field lists: every member of each struct, in declaration order. A member added to one of
// these structs must be added here, or the ranks that did not run a test see its default
// (tests/calibrate/result_codec_test.cpp sets every member and compares).
template <class Io>
void Fields(Io& io, kernel::CurvePoint& p) {
  io(p.step, p.axial_strain, p.axial_stress, p.radial_stress, p.deviator, p.mean_effective,
     p.volumetric_strain, p.excess_pore_pressure, p.coordination_number, p.porosity, p.bonds_intact,
     p.bonds_broken_tensile, p.bonds_broken_shear, p.bond_max_tension, p.bond_max_shear,
     p.inertial_number, p.force_ratio);
}

template <class Io>
void Fields(Io& io, kernel::PreparationAttempt& a) {
  io(a.friction, a.porosity);
}

template <class Io>
void Fields(Io& io, kernel::PorosityShell& s) {
  io(s.distance_from_wall_min, s.distance_from_wall_max, s.porosity);
}

template <class Io>
void Fields(Io& io, kernel::PackingStructure& s) {
  io(s.porosity, s.porosity_core, s.core_margin, s.mean_diameter, s.radial_profile,
     s.coordination_whole_sample, s.coordination_without_rattlers, s.rattlers, s.contacts, s.fabric,
     s.fabric_deviator_axial, s.fabric_deviator_axial_core);
}

template <class Io>
void Fields(Io& io, kernel::TriaxialResult& r) {
  io(r.status, r.message, r.particles, r.porosity_generated, r.porosity_consolidated,
     r.porosity_target, r.porosity_tolerance, r.warnings, r.generation_friction,
     r.preparation_method, r.preparation_attempts, r.generation_steps, r.consolidation_steps,
     r.shear_steps, r.bonds_installed, r.time_step, r.critical_time_step, r.stability_limit,
     r.stability_checks, r.time_step_limit, r.time_step_over_limit, r.axial_strain_rate,
     r.confining_stress_consolidated, r.structure, r.curve, r.wall_time_s,
     r.preparation_wall_time_s, r.consolidation_wall_time_s, r.shear_wall_time_s,
     r.particle_steps_per_s);
}

template <class Io>
void Fields(Io& io, kernel::ShearSpring& s) {
  io(s.first, s.second, s.force, s.rolling_moment);
}

template <class Io>
void Fields(Io& io, kernel::Packing& p) {
  io(p.positions, p.radii, p.particle_density, p.cylinder_radius, p.bottom_z, p.top_z, p.method,
     p.generation_friction, p.confining_stress, p.porosity, p.porosity_generated,
     p.generation_steps, p.consolidation_steps, p.shear_springs);
}

template <class Io>
void Fields(Io& io, kernel::PreparedSample& s) {
  io(s.status, s.message, s.packing, s.attempts, s.total_steps);
}

std::string EncodeResult(const kernel::TriaxialResult& result) { return ToBytes(result); }
kernel::TriaxialResult DecodeResult(const std::string& bytes) {
  return FromBytes<kernel::TriaxialResult>(bytes);
}

std::string EncodePacking(const kernel::Packing& packing) { return ToBytes(packing); }
kernel::Packing DecodePacking(const std::string& bytes) {
  return FromBytes<kernel::Packing>(bytes);
}

std::string EncodePreparedSample(const kernel::PreparedSample& sample) { return ToBytes(sample); }
kernel::PreparedSample DecodePreparedSample(const std::string& bytes) {
  return FromBytes<kernel::PreparedSample>(bytes);
}

}  // namespace triaxcal::calibrate::distributed
