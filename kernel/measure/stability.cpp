#include "kernel/measure/stability.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <vector>

#include "kernel/core/error.h"

namespace triaxcal::kernel {
namespace {

using Matrix3 = Eigen::Matrix3d;

// kn n n^T + ks (I - n n^T) and the rotational ks a^2 (I - n n^T) of one contact, added to a
// particle's sums.
struct StiffnessSums {
  Matrix3 translational = Matrix3::Zero();
  Matrix3 rotational = Matrix3::Zero();
  int contacts = 0;

  void Add(const Vec3& normal, double kn, double ks, double arm) {
    const Eigen::Vector3d n(normal.x, normal.y, normal.z);
    const Matrix3 nn = n * n.transpose();
    const Matrix3 tangential = Matrix3::Identity() - nn;
    translational += kn * nn + ks * tangential;
    rotational += ks * arm * arm * tangential;
    ++contacts;
  }
};

double LargestEigenvalue(const Matrix3& m) {
  Eigen::SelfAdjointEigenSolver<Matrix3> solver;
  solver.computeDirect(m, Eigen::EigenvaluesOnly);
  return solver.eigenvalues().maxCoeff();
}

}  // namespace

StepStability StabilityLimit(const Engine& engine) {
  const Particles& p = engine.particles();
  const std::size_t n = p.size();
  std::vector<StiffnessSums> sums(n);
  const LinearContactParams& law = engine.contact_model().linear;
  const ContactList& list = engine.contacts();
  for (std::size_t k = 0; k < list.size(); ++k) {
    if (!list.active[k]) continue;
    const std::int32_t i = list.first[k], j = list.second[k];
    const Vec3 d = p.position[j] - p.position[i];
    const double dist = Norm(d);
    if (!(dist > 0.0)) continue;
    const Vec3 normal = d * (1.0 / dist);
    const double overlap = p.radius[i] + p.radius[j] - dist;
    sums[i].Add(normal, law.normal_stiffness, law.shear_stiffness, p.radius[i] - 0.5 * overlap);
    sums[j].Add(normal, law.normal_stiffness, law.shear_stiffness, p.radius[j] - 0.5 * overlap);
  }
  const int planes = static_cast<int>(engine.planes().size());
  const int walls = planes + static_cast<int>(engine.cylinders().size());
  for (int w = 0; w < walls; ++w) {
    const LinearContactParams& wall_law =
        w < planes ? engine.planes()[w].contact : engine.cylinders()[w - planes].contact;
    for (std::size_t i = 0; i < n; ++i) {
      if (!engine.wall_history(w, i).active) continue;
      const WallContactGeometry g =
          w < planes ? engine.planes()[w].Probe(p.position[i], p.radius[i])
                     : engine.cylinders()[w - planes].Probe(p.position[i], p.radius[i]);
      sums[i].Add(g.normal, wall_law.normal_stiffness, wall_law.shear_stiffness,
                  p.radius[i] - 0.5 * g.overlap);
    }
  }
  StepStability out;
  out.limit_s = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    if (sums[i].contacts == 0) continue;
    const double mass = 1.0 / p.inv_mass[i], inertia = 1.0 / p.inv_inertia[i];
    const double omega_t2 = LargestEigenvalue(sums[i].translational) / mass;
    const double omega_r2 = LargestEigenvalue(sums[i].rotational) / inertia;
    const double limit = 2.0 / std::sqrt(std::max(omega_t2, omega_r2));
    if (limit < out.limit_s) {
      out.limit_s = limit;
      out.particle_id = p.id[i];
      out.contacts = sums[i].contacts;
      out.rotational = omega_r2 > omega_t2;
    }
  }
  return out;
}

std::string UnstableStepMessage(const Engine& engine, const std::string& stage) {
  const StepStability s = StabilityLimit(engine);
  if (engine.time_step() <= s.limit_s) return "";
  return "time step " + FormatValue(engine.time_step()) + " s above the stability limit " +
         FormatValue(s.limit_s) + " s during " + stage + " (particle " +
         std::to_string(s.particle_id) + ", " + std::to_string(s.contacts) + " contacts, its " +
         (s.rotational ? "rotational" : "translational") +
         " mode): lower engine.time_step_safety (now " +
         FormatValue(engine.options().time_step_safety) + "; default 0.2)";
}

}  // namespace triaxcal::kernel
