// Normal sub-models: the elastic normal force of a contact from its overlap (LAMMPS GRANULAR's
// "normal" sub-model), and the stiffness factors of Hertz's law and its power-law form. Each is a
// small struct built once per pass from the contact parameters, whose functions are branch-free
// arithmetic on one contact's doubles, so that the scalar code and the SIMD pass run the same
// formula (contact_law.h).
#pragma once

#include <cmath>

#include "kernel/core/vector_pow.h"

namespace triaxcal::kernel {

// Linear spring (PFC's "linear" model, LAMMPS's "hooke"): Fn = kn * overlap, N, compressive
// positive; negative (tension) for a bonded contact pulled apart (contact_bond.h decides whether
// it carries it).
struct HookeNormal {
  double stiffness = 0.0;  // kn, N/m

  double Force(double overlap) const { return stiffness * overlap; }
};

// Hertz's normal force and Mindlin's no-slip shear stiffness of two elastic spheres (PFC's
// "hertz" model, LIGGGHTS's "hertz", LAMMPS's "hertz/material"), of shear modulus G and
// Poisson's ratio nu, effective radius R* = r1 r2 / (r1 + r2) (a wall: R* = r1), overlap delta:
//   contact radius   a  = sqrt(R* delta);
//   normal force     Fn = 4/3 E* a delta = 4/3 E* sqrt(R*) delta^(3/2), E* = G / (1 - nu);
//   shear stiffness  ks = 8 G* a,                                       G* = G / (2 (2 - nu)),
// E* and G* those of two bodies of the same material (1 / E* = 2 (1 - nu^2) / E). These are
// PFC's definitions: its h_n = 2 G sqrt(2 R) / (3 (1 - nu)) with R = 2 R* and its
// k_s = 2 (3 G^2 (1 - nu) R)^(1/3) / (2 - nu) Fn^(1/3) are the same numbers. So the law is the
// linear one with kn = 4/3 E* a (secant) and ks = 8 G* a (tangent): HertzCoefficients gives the
// coefficients, HertzContactRadius the factor a, and the linear sub-models run on their product.
// A law's normal and shear stiffness coefficients: kn and ks, N/m, for the linear law; 4/3 E*
// and 8 G*, N/m^2, for Hertz-Mindlin.
struct StiffnessCoefficients {
  double normal = 0.0;
  double shear = 0.0;
};

inline StiffnessCoefficients HertzCoefficients(double shear_modulus, double poisson_ratio) {
  const double e_star = shear_modulus / (1.0 - poisson_ratio);
  const double g_star = shear_modulus / (2.0 * (2.0 - poisson_ratio));
  return {4.0 / 3.0 * e_star, 8.0 * g_star};
}

// a = sqrt(R* |delta|), m: the Hertz contact radius; taken of |delta| so that a bonded contact
// pulled apart answers with the mirror image of the compressive law (contact_bond.h).
inline double HertzContactRadius(double overlap, double effective_radius) {
  return std::sqrt(effective_radius * std::fabs(overlap));
}

// Hertz's exponent, Fn ~ delta^(3/2), and the range its power-law form takes (1: linear in the
// overlap; 3 is beyond any grain contact measured).
constexpr double kHertzExponent = 1.5;
constexpr double kMinNormalExponent = 1.0;
constexpr double kMaxNormalExponent = 3.0;

// The power-law generalisation of Hertz's law, of exponent alpha (normal_exponent):
//   Fn = 4/3 E* R*^(2 - alpha) delta^alpha,   ks = 8 G* R*^(2 - alpha) delta^(alpha - 1),
// the linear sub-models on the factor s = R* (delta / R*)^(alpha - 1), m, in place of a. At
// alpha = 3/2 it is Hertz-Mindlin (s = a); alpha = 2 is the cone of Goddard's conical asperities
// (Proc. R. Soc. A 430, 105, 1990), whose contact stiffness grows as Fn^(1/2), not Fn^(1/3):
// rough grains, whose asperities yield first, stiffen faster with load than smooth spheres. The
// shear stiffness keeps Mindlin's ratio to the secant normal stiffness, 8 G* / (4/3 E*). Taken
// of |delta|, as HertzContactRadius.
inline double PowerLawContactScale(double overlap, double effective_radius, double exponent) {
  return effective_radius * VectorPow(std::fabs(overlap) / effective_radius, exponent - 1.0);
}

}  // namespace triaxcal::kernel
