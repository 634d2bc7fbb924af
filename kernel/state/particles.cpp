#include "kernel/state/particles.h"

#include <omp.h>

#include "kernel/core/constants.h"
#include "kernel/state/particle_split.h"

namespace triaxcal::kernel {

void Particles::Add(const Vec3& position_m, double radius_m, double density_kg_m3,
                    std::int32_t stable_id) {
  position.push_back(position_m);
  velocity.emplace_back();
  angular_velocity.emplace_back();
  force.emplace_back();
  torque.emplace_back();
  radius.push_back(0.0);
  inv_mass.push_back(0.0);
  inv_inertia.push_back(0.0);
  density.push_back(density_kg_m3);
  id.push_back(stable_id);
  SetRadius(size() - 1, radius_m);
}

void Particles::SetRadius(std::size_t i, double radius_m) {
  radius[i] = radius_m;
  const double mass = density[i] * 4.0 / 3.0 * kPi * radius_m * radius_m * radius_m;
  inv_mass[i] = 1.0 / mass;
  inv_inertia[i] = 1.0 / (0.4 * mass * radius_m * radius_m);  // solid sphere: I = 2/5 m r^2
}

void Particles::Resize(std::size_t n) {
  position.resize(n);
  velocity.resize(n);
  angular_velocity.resize(n);
  force.resize(n);
  torque.resize(n);
  radius.resize(n);
  inv_mass.resize(n);
  inv_inertia.resize(n);
  density.resize(n);
  id.resize(n);
}

void Particles::GatherInto(const std::vector<std::int32_t>& order, long begin, long end,
                           Particles* to) const {
  GatherByOrder(order, position, &to->position, begin, end);
  GatherByOrder(order, velocity, &to->velocity, begin, end);
  GatherByOrder(order, angular_velocity, &to->angular_velocity, begin, end);
  GatherByOrder(order, force, &to->force, begin, end);
  GatherByOrder(order, torque, &to->torque, begin, end);
  GatherByOrder(order, radius, &to->radius, begin, end);
  GatherByOrder(order, inv_mass, &to->inv_mass, begin, end);
  GatherByOrder(order, inv_inertia, &to->inv_inertia, begin, end);
  GatherByOrder(order, density, &to->density, begin, end);
  GatherByOrder(order, id, &to->id, begin, end);
}

void Particles::Swap(Particles* other) {
  position.swap(other->position);
  velocity.swap(other->velocity);
  angular_velocity.swap(other->angular_velocity);
  force.swap(other->force);
  torque.swap(other->torque);
  radius.swap(other->radius);
  inv_mass.swap(other->inv_mass);
  inv_inertia.swap(other->inv_inertia);
  density.swap(other->density);
  id.swap(other->id);
}

void Particles::Permute(const std::vector<std::int32_t>& order, int threads, Particles* scratch) {
  scratch->Resize(size());  // nothing to do in steady state
  const long n = static_cast<long>(size());
#pragma omp parallel num_threads(threads)
  {
    const int thread = omp_get_thread_num(), team = omp_get_num_threads();
    GatherInto(order, ParticleSplit(n, thread, team), ParticleSplit(n, thread + 1, team), scratch);
  }
  Swap(scratch);
}

}  // namespace triaxcal::kernel
