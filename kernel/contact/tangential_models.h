// Tangential sub-models: the shear force of a contact (LAMMPS GRANULAR's "tangential"
// sub-model; a Mindlin model goes beside this one). A history model keeps its spring in the
// contact history and first carries it into the current contact frame (RotateShearHistory), then
// adds this step's increment; Coulomb's limit and the bond act on the result (contact_law.h).
// Branch-free arithmetic on one contact's values, as the other sub-models.
#pragma once

#include "kernel/core/vec3.h"

namespace triaxcal::kernel {

// The stored shear force `history` (N) carried into the current contact frame, whose unit normal
// is `normal`: turned into the current tangent plane, its magnitude kept. Projection shortens it
// by the factor sqrt(1 - x), x = (s.n)^2 / |s|^2 (the squared sine of the normal's turn in one
// step, ~1e-10 in quasi-static shearing); the projection is undone to second order,
// 1 / sqrt(1 - x) = 1 + x / 2 + O(x^2), which saves a square root (LAMMPS GRANULAR's
// linear_history projects and rescales the same way, after Luding, Granular Matter 10, 235,
// 2008, eq. 17).
inline Vec3 RotateShearHistory(const Vec3& history, const Vec3& normal) {
  const double off_plane = Dot(history, normal);
  const double magnitude2 = SquaredNorm(history);
  const double keep = magnitude2 > 0.0 ? 1.0 + 0.5 * off_plane * off_plane / magnitude2 : 1.0;
  return (history - normal * off_plane) * keep;
}

// Linear incremental shear spring (PFC's "linear" model, LAMMPS's "linear_history"):
// Fs += ks * vt * dt, the history first carried into the current frame.
struct LinearHistoryTangential {
  double stiffness = 0.0;     // ks, N/m
  double stiffness_dt = 0.0;  // ks * dt, N s/m: the increment per unit tangential velocity

  // The shear force before Coulomb's limit and the bond act, N, from the stored one, the current
  // unit normal and the tangential relative velocity at the contact point, m/s.
  Vec3 Trial(const Vec3& history, const Vec3& normal, const Vec3& tangential_velocity) const {
    return RotateShearHistory(history, normal) + tangential_velocity * stiffness_dt;
  }
};

}  // namespace triaxcal::kernel
