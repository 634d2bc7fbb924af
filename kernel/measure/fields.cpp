#include "kernel/measure/fields.h"

namespace triaxcal::kernel {

std::vector<Vec3> PositionsById(const Engine& engine) {
  const Particles& p = engine.particles();
  std::vector<Vec3> out(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) out[p.id[i]] = p.position[i];
  return out;
}

FieldSnapshot CaptureFields(const Engine& engine, const std::vector<Vec3>& reference_by_id,
                            double axial_strain) {
  const Particles& p = engine.particles();
  FieldSnapshot s;
  s.axial_strain = axial_strain;
  s.particles.resize(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    ParticleField& f = s.particles[p.id[i]];
    f.id = p.id[i];
    f.position = p.position[i];
    f.radius = p.radius[i];
    f.velocity = p.velocity[i];
    f.displacement =
        reference_by_id.empty() ? Vec3() : p.position[i] - reference_by_id[p.id[i]];
  }
  const ContactList& c = engine.contacts();
  for (std::size_t k = 0; k < c.size(); ++k) {
    if (!c.active[k]) continue;
    const std::int32_t i = c.first[k], j = c.second[k];
    ContactField f;
    f.id1 = p.id[i];
    f.id2 = p.id[j];
    f.center1 = p.position[i];
    f.center2 = p.position[j];
    const Vec3 n = (p.position[j] - p.position[i]) / Norm(p.position[j] - p.position[i]);
    const Vec3 force = c.force(k);  // on the first particle; compression pushes it along -n
    f.normal_force = -Dot(force, n);
    f.shear_force = Norm(force + n * f.normal_force);
    f.bonded = c.bonded[k] != 0;
    s.contacts.push_back(f);
  }
  return s;
}

}  // namespace triaxcal::kernel
