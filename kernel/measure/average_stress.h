// The average stress of a granular sample from its contact forces (Love 1927, Weber 1966):
//
//   sigma_ij = -(1 / V) sum_c f_i^c l_j^c,
//
// over every force-carrying contact c: for a particle pair, f the force on the first particle
// and l the branch vector from the first particle's centre to the second's; for a wall contact,
// f the wall's force on the particle and l the half-branch from the particle's centre to the
// contact point (radius - overlap / 2 along the normal). The sign makes compression positive,
// as the wall gauges. V is the sample's volume (the caller's: the walls' enclosure).
//
// It is the stress the walls report when the particles are in static equilibrium without body
// forces: each particle's forces then sum to zero, so sum_c (x^c - x_p) f^c over its contacts
// equals sum_c x^c f^c, and summed over the particles the internal contacts' terms give the
// branch-vector sum above while the wall contacts' leave the tractions' first moment over the
// boundary, V times the mean wall stress (platens: F H / (A H) = F / A; cylinder: the mean of
// xx and yy is F / (2 pi R H)). Inertia (the unbalanced forces), gravity and the half-overlap
// between a contact point and a wall's surface make the difference.
#pragma once

#include <Eigen/Core>

#include "kernel/engine.h"

namespace triaxcal::kernel {

// Pa, compression positive; symmetric only in equilibrium (the torques' imbalance is its
// antisymmetric part). Pair forces are those of the last force pass (their dashpots and bonds
// included); wall forces are rebuilt from the current overlap and shear history as linear
// springs (kn overlap along the normal plus the shear spring, which the walls' tallies use too),
// dashpots left out. `volume` m^3, > 0.
Eigen::Matrix3d AverageStress(const Engine& engine, double volume);

}  // namespace triaxcal::kernel
