// Scalar measurements of an engine's state. They read the state as the last Step() left it and
// sum in particle order, so their values do not depend on the thread count.
#pragma once

#include "kernel/core/vec3.h"
#include "kernel/engine.h"

namespace triaxcal::kernel {

// Translational + rotational kinetic energy, J, from the half-step velocities.
double KineticEnergy(const Engine& engine);
// Elastic energy stored in particle-particle and particle-wall springs, J:
// sum Fn^2 / (2 kn) + |Fs|^2 / (2 ks).
double ContactStrainEnergy(const Engine& engine);
// Gravitational potential energy relative to z = 0, J.
double GravitationalEnergy(const Engine& engine);
// Total linear momentum, kg m/s.
Vec3 LinearMomentum(const Engine& engine);

// Number of particle-particle contacts carrying force (touching or bonded).
long ActiveContactCount(const Engine& engine);
// Mean particle-particle contacts per particle, 2 Nc / N.
double ContactsPerParticle(const Engine& engine);

// Coordination number in a sphere (eq. 2, docs/paper_facts.md): Cn = 2 Nc / Nb, with Nb the balls
// whose centres lie inside and Nc the contacts whose contact points lie inside.
struct Coordination {
  long balls = 0;
  long contacts = 0;
  double number = 0.0;  // 0 when the sphere holds no ball
};
Coordination CoordinationInSphere(const Engine& engine, const Vec3& center, double radius);

// Porosity inside a sphere: 1 - (solid volume inside) / (sphere volume). Balls cut by the
// sphere's surface count with their exact lens volume; overlaps between balls are neglected
// (they are a fraction ~1e-4 of the solid at servo stresses).
double PorosityInSphere(const Engine& engine, const Vec3& center, double radius);
// Calls f(r_i, r_j, d_ij) with the radii and the centre distance of every pair in the engine's
// neighbour list (every touching pair is in it: its skin outlasts any step since the rebuild).
template <typename F>
void ForEachListedPair(const Engine& engine, F&& f) {
  const Particles& p = engine.particles();
  const ContactList& c = engine.contacts();
  for (std::size_t k = 0; k < c.size(); ++k) {
    const std::int32_t i = c.first[k], j = c.second[k];
    f(p.radius[i], p.radius[j], Norm(p.position[j] - p.position[i]));
  }
}

// Total volume of all spheres, m^3 (what their mass stands for: mass / particle density).
double SolidVolume(const Engine& engine);
// The part of SolidVolume that is not space the solid takes inside the walls, m^3: the lenses
// where touching spheres overlap (counted twice in SolidVolume) and the caps of spheres that
// overlap a wall (outside it). A few 1e-4 of the solid at 100-300 kPa with kn = 60 kN/m, more
// with softer contacts: the order of the tolerance porosities are held to.
double OverlapVolume(const Engine& engine);
// Volume of the intersection of two spheres of radii r1, r2 whose centres are d apart, m^3.
double SphereIntersectionVolume(double r1, double r2, double d);

// Unbalanced-force ratio: mean |net force| over particles / mean |contact force| over active
// contacts (PFC's "mean ratio"). 0 with no contacts.
double UnbalancedForceRatio(const Engine& engine);
// Mean magnitude of the active particle-particle contact forces, N.
double MeanContactForce(const Engine& engine);

// The intact contact bonds and the largest forces they carry now, N: tension (the pull apart, 0
// when every bonded contact is compressed) and the shear force's magnitude, to set beside the
// bond strengths (a bond breaks when either exceeds its strength, contact_bond.h).
struct BondLoads {
  long intact = 0;
  double max_tension = 0.0;
  double max_shear = 0.0;
};
BondLoads LargestBondLoads(const Engine& engine);

}  // namespace triaxcal::kernel
