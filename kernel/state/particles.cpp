#include "kernel/state/particles.h"

#include "kernel/core/constants.h"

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

void Particles::Permute(const std::vector<std::int32_t>& order, int threads, Particles* scratch) {
  PermuteByOrder(order, threads, &position, &scratch->position);
  PermuteByOrder(order, threads, &velocity, &scratch->velocity);
  PermuteByOrder(order, threads, &angular_velocity, &scratch->angular_velocity);
  PermuteByOrder(order, threads, &force, &scratch->force);
  PermuteByOrder(order, threads, &torque, &scratch->torque);
  PermuteByOrder(order, threads, &radius, &scratch->radius);
  PermuteByOrder(order, threads, &inv_mass, &scratch->inv_mass);
  PermuteByOrder(order, threads, &inv_inertia, &scratch->inv_inertia);
  PermuteByOrder(order, threads, &density, &scratch->density);
  PermuteByOrder(order, threads, &id, &scratch->id);
}

}  // namespace triaxcal::kernel
