// Particle state, SI units, one array per quantity (positions, velocities, ...): each hot loop
// streams only the arrays it needs, and a particle's 3-vector is one contiguous load. Index i is
// a particle's place in memory, which the engine changes when it sorts particles into cell order;
// `id` is the stable identity given at creation and never changes.
#pragma once

#include <cstdint>
#include <vector>

#include "kernel/core/vec3.h"

namespace triaxcal::kernel {

// One thread's part of a reordering: new index k in [begin, end) gets old index order[k]. The
// target is a buffer the caller keeps and swaps in afterwards, so that a reorder neither
// allocates nor zero-fills (serial work that made the rebuild's reordering slower on 2 threads
// than on 1). For the particle arrays and anything else kept per particle (the engine's wall
// histories).
template <typename T>
void GatherByOrder(const std::vector<std::int32_t>& order, const std::vector<T>& from,
                   std::vector<T>* to, long begin, long end) {
  const T* __restrict source = from.data();
  T* __restrict target = to->data();
  const std::int32_t* __restrict index = order.data();
  for (long k = begin; k < end; ++k) target[k] = source[index[k]];
}

struct Particles {
  std::vector<Vec3> position;          // centre, m
  std::vector<Vec3> velocity;          // at the last half step (leapfrog), m/s
  std::vector<Vec3> angular_velocity;  // at the last half step, rad/s
  // Net force and torque of the last step (contacts, walls, gravity) before local damping, N and
  // N m.
  std::vector<Vec3> force, torque;
  std::vector<double> radius;       // m
  std::vector<double> inv_mass;     // 1/kg
  std::vector<double> inv_inertia;  // 1/(kg m^2)
  std::vector<double> density;      // kg/m^3, kept so mass follows radius changes
  std::vector<std::int32_t> id;     // stable identity

  std::size_t size() const { return position.size(); }
  double mass(std::size_t i) const { return 1.0 / inv_mass[i]; }

  // Appends a sphere at rest. Mass and inertia follow from radius and density.
  void Add(const Vec3& position_m, double radius_m, double density_kg_m3, std::int32_t stable_id);

  // Sets radius (and mass and inertia from the density) of particle i.
  void SetRadius(std::size_t i, double radius_m);

  // Sizes every array to n (new entries zero).
  void Resize(std::size_t n);
  // GatherByOrder for every array, into `to` (sized like this one).
  void GatherInto(const std::vector<std::int32_t>& order, long begin, long end,
                  Particles* to) const;
  void Swap(Particles* other);
  // Reorders every array so that new index k holds old index order[k], on `threads` OpenMP
  // threads (each the range of ParticleSplit: the result is the same for any count), using
  // and refilling `scratch`'s arrays as buffers.
  void Permute(const std::vector<std::int32_t>& order, int threads, Particles* scratch);
};

}  // namespace triaxcal::kernel
