#include "kernel/bench/reference_loop.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "kernel/core/error.h"
#include "kernel/neighbor/cell_grid.h"
#include "kernel/neighbor/contact_list.h"
#include "kernel/state/leapfrog_update.h"

namespace triaxcal::kernel {
namespace {

double TouchingPerParticle(const Particles& p, const ContactList& list) {
  long touching = 0;
  for (std::size_t k = 0; k < list.size(); ++k) {
    const std::int32_t i = list.first[k], j = list.second[k];
    const double reach = p.radius[i] + p.radius[j];
    touching += SquaredNorm(p.position[j] - p.position[i]) < reach * reach;
  }
  return p.size() > 0 ? 2.0 * static_cast<double>(touching) / static_cast<double>(p.size()) : 0.0;
}

// The loop's whole state: its own copy of the particles, list and walls.
class ReferenceLoop {
 public:
  ReferenceLoop(const Engine& engine, double skin)
      : p_(engine.particles()),
        planes_(engine.planes()),
        cylinders_(engine.cylinders()),
        law_(engine.contact_model().linear),
        dt_(engine.time_step()),
        alpha_(engine.options().local_damping),
        skin_(skin) {
    TRIAXCAL_CHECK(engine.contact_model().bond.tensile == 0.0);
    for (const auto& w : planes_) TRIAXCAL_CHECK(w.contact.friction == 0.0);
    for (const auto& w : cylinders_) TRIAXCAL_CHECK(w.contact.friction == 0.0);
    // The engine's list, histories included, rebuilt for the current positions (the engine's
    // was built at its last rebuild), so the displacement test starts from here.
    list_ = engine.contacts();
    BuildList();
    force_.resize(p_.size());
    torque_.resize(p_.size());
  }

  void Run(long steps) {
    for (long s = 0; s < steps; ++s) Step();
  }

  const Particles& particles() const { return p_; }
  const ContactList& list() const { return list_; }
  long rebuilds() const { return rebuilds_; }
  double top_platen_force() const { return top_platen_force_; }

 private:
  void BuildList() {
    double r_max = 0.0;
    for (const double r : p_.radius) r_max = std::max(r_max, r);
    grid_.Build(p_, 2.0 * r_max + skin_);
    RebuildContactList(p_, grid_, skin_, {}, 1, &list_);
    reference_ = p_.position;
    max_displacement_ = 0.0;
  }

  void Step() {
    if (2.0 * max_displacement_ > skin_) {
      BuildList();
      ++rebuilds_;
    }
    const long n = static_cast<long>(p_.size());
    Vec3* __restrict f = force_.data();
    Vec3* __restrict t = torque_.data();
    const Vec3* __restrict x = p_.position.data();
    const Vec3* __restrict v = p_.velocity.data();
    const Vec3* __restrict w = p_.angular_velocity.data();
    const double* __restrict r = p_.radius.data();
    std::fill(force_.begin(), force_.end(), Vec3());
    std::fill(torque_.begin(), torque_.end(), Vec3());
    const double kn = law_.normal_stiffness, ks_dt = law_.shear_stiffness * dt_;
    const double mu = law_.friction;
    const long pairs = static_cast<long>(list_.size());
    for (long k = 0; k < pairs; ++k) {
      const std::int32_t i = list_.first[k], j = list_.second[k];
      const Vec3 d = x[j] - x[i];
      const double reach = r[i] + r[j];
      const double dist2 = SquaredNorm(d);
      if (dist2 >= reach * reach) {
        list_.shear_x[k] = list_.shear_y[k] = list_.shear_z[k] = 0.0;
        list_.active[k] = 0;
        continue;
      }
      const double dist = std::sqrt(dist2);
      const Vec3 nrm = d * (1.0 / dist);
      const double overlap = reach - dist;
      const double arm_i = r[i] - 0.5 * overlap, arm_j = r[j] - 0.5 * overlap;
      const Vec3 vrel = v[j] - v[i] - Cross(w[i] * arm_i + w[j] * arm_j, nrm);
      const Vec3 vt = vrel - nrm * Dot(vrel, nrm);
      // The engine's shear-history rotation (linear_contact.h), then the increment.
      Vec3 s(list_.shear_x[k], list_.shear_y[k], list_.shear_z[k]);
      const double off = Dot(s, nrm), s2 = SquaredNorm(s);
      const double keep = s2 > 0.0 ? 1.0 + 0.5 * off * off / s2 : 1.0;
      s = (s - nrm * off) * keep + vt * ks_dt;
      const double fn = kn * overlap, limit = mu * fn, m2 = SquaredNorm(s);
      if (m2 > limit * limit) s = s * (limit / std::sqrt(m2));
      list_.shear_x[k] = s.x;
      list_.shear_y[k] = s.y;
      list_.shear_z[k] = s.z;
      list_.active[k] = 1;
      const Vec3 fc = s - nrm * fn;
      const Vec3 lever = Cross(nrm, s);
      f[i] += fc;
      f[j] -= fc;
      t[i] += lever * arm_i;
      t[j] += lever * arm_j;
    }
    // Walls, then the update; both in one pass over the particles.
    double top_force = 0.0;
    double largest = 0.0;
    for (long i = 0; i < n; ++i) {
      Vec3 fi = f[i];
      const Vec3 xi = x[i];
      for (std::size_t wl = 0; wl < planes_.size(); ++wl) {
        const PlaneWall& plane = planes_[wl];
        const double overlap = r[i] - plane.Distance(xi);
        if (overlap > 0.0) {  // the platens are wider than the sample: no edge test
          const double fn = plane.contact.normal_stiffness * overlap;
          fi += plane.normal * fn;
          if (static_cast<int>(wl) == SampleWalls().top) top_force += fn;
        }
      }
      for (const CylinderWall& cyl : cylinders_) {
        const double dx = xi.x - cyl.center_x, dy = xi.y - cyl.center_y;
        const double rho = std::sqrt(dx * dx + dy * dy);
        const double overlap = r[i] - (cyl.radius - rho);
        if (overlap > 0.0 && rho > 0.0) {
          const double fn = cyl.contact.normal_stiffness * overlap / rho;
          fi.x -= fn * dx;
          fi.y -= fn * dy;
        }
      }
      Vec3& vi = p_.velocity[i];
      Vec3& wi = p_.angular_velocity[i];
      const double im = p_.inv_mass[i] * dt_, ii = p_.inv_inertia[i] * dt_;
      vi = Vec3(vi.x + LocallyDamped(fi.x, vi.x, alpha_) * im,
                vi.y + LocallyDamped(fi.y, vi.y, alpha_) * im,
                vi.z + LocallyDamped(fi.z, vi.z, alpha_) * im);
      const Vec3 ti = t[i];
      wi = Vec3(wi.x + LocallyDamped(ti.x, wi.x, alpha_) * ii,
                wi.y + LocallyDamped(ti.y, wi.y, alpha_) * ii,
                wi.z + LocallyDamped(ti.z, wi.z, alpha_) * ii);
      p_.position[i] += vi * dt_;
      largest = std::max(largest, SquaredNorm(p_.position[i] - reference_[i]));
    }
    max_displacement_ = std::sqrt(largest);
    top_platen_force_ = top_force;
    for (auto& plane : planes_) plane.Move(dt_);
    for (auto& cyl : cylinders_) cyl.Move(dt_);
  }

  Particles p_;
  std::vector<PlaneWall> planes_;
  std::vector<CylinderWall> cylinders_;
  LinearContactParams law_;
  double dt_, alpha_, skin_;
  ContactList list_;
  CellGrid grid_;
  std::vector<Vec3> force_, torque_, reference_;
  double max_displacement_ = 0.0;
  double top_platen_force_ = 0.0;
  long rebuilds_ = 0;
};

}  // namespace

ReferenceLoopResult RunReferenceLoop(const KernelBenchOptions& bench) {
  KernelBenchOptions options = bench;
  options.threads = 1;
  options.bond_strength = 0.0;
  auto engine = BuildBenchEngine(options);
  ReferenceLoop loop(*engine, engine->options().skin);

  ReferenceLoopResult result;
  result.particles = static_cast<long>(engine->particles().size());
  result.steps = options.steps;
  result.touching_per_particle = TouchingPerParticle(loop.particles(), loop.list());
  engine->Run(options.steps);
  result.engine_top_platen_force_n = engine->planes()[SampleWalls().top].tally.normal_force;

  const double start = omp_get_wtime();
  loop.Run(options.steps);
  result.wall_time_s = omp_get_wtime() - start;
  result.particle_steps_per_s =
      static_cast<double>(result.particles) * options.steps / result.wall_time_s;
  result.touching_per_particle_end = TouchingPerParticle(loop.particles(), loop.list());
  result.listed_pairs = static_cast<long>(loop.list().size());
  result.rebuilds = loop.rebuilds();
  result.top_platen_force_n = loop.top_platen_force();
  return result;
}

}  // namespace triaxcal::kernel
