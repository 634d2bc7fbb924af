#include "kernel/measure/measurements.h"

#include <algorithm>
#include <cmath>

#include "kernel/core/constants.h"

namespace triaxcal::kernel {

double KineticEnergy(const Engine& engine) {
  const Particles& p = engine.particles();
  double e = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    e += 0.5 * SquaredNorm(p.velocity[i]) / p.inv_mass[i];
    e += 0.5 * SquaredNorm(p.angular_velocity[i]) / p.inv_inertia[i];
  }
  return e;
}

namespace {

// Adds to *e the elastic energy of one contact's normal and shear springs, J, at overlap `overlap`
// (m) and effective radius R* (m), with shear force `shear` (N): kn delta^2 / 2 + |Fs|^2 / (2 ks)
// for the linear law; for Hertz-Mindlin the integral of Fn = 4/3 E* sqrt(R*) delta^(3/2), 2/5 Fn
// delta (its power-law form: Fn delta / (alpha + 1)), and the shear spring's at its present
// stiffness 8 G* a. (The rolling springs' are left out.)
void AddSpringEnergy(const LinearContactParams& law, double overlap, double effective_radius,
                     const Vec3& shear, double* e) {
  if (!law.hertz()) {
    *e += 0.5 * law.normal_stiffness * overlap * overlap;
    *e += 0.5 * SquaredNorm(shear) / law.shear_stiffness;
    return;
  }
  const double shear_stiffness =
      law.Coefficients().shear * law.StiffnessScale(overlap, effective_radius);
  // Fn delta / (alpha + 1): 2/5 for Hertz (the product kept, for its bits), 1 / (alpha + 1) for
  // its power-law form.
  const double fraction = law.power_law() ? 1.0 / (law.normal_exponent + 1.0) : 0.4;
  *e += fraction * law.NormalSpringForce(overlap, effective_radius) * overlap;
  if (shear_stiffness > 0.0) *e += 0.5 * SquaredNorm(shear) / shear_stiffness;
}

}  // namespace

double ContactStrainEnergy(const Engine& engine) {
  const Particles& p = engine.particles();
  const ContactList& c = engine.contacts();
  const LinearContactParams& law = engine.contact_model().linear;
  double e = 0.0;
  for (std::size_t k = 0; k < c.size(); ++k) {
    if (!c.active[k]) continue;
    const std::int32_t i = c.first[k], j = c.second[k];
    const double overlap = p.radius[i] + p.radius[j] - Norm(p.position[j] - p.position[i]);
    AddSpringEnergy(law, overlap, p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]),
                    c.history(k).shear_force, &e);
  }
  const int planes = static_cast<int>(engine.planes().size());
  const int walls = planes + static_cast<int>(engine.cylinders().size());
  for (int w = 0; w < walls; ++w) {
    const LinearContactParams& wl =
        w < planes ? engine.planes()[w].contact : engine.cylinders()[w - planes].contact;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const ContactHistory& h = engine.wall_history(w, i);
      if (!h.active) continue;
      const WallContactGeometry g =
          w < planes ? engine.planes()[w].Probe(p.position[i], p.radius[i])
                     : engine.cylinders()[w - planes].Probe(p.position[i], p.radius[i]);
      AddSpringEnergy(wl, g.overlap > 0.0 ? g.overlap : 0.0, p.radius[i], h.shear_force, &e);
    }
  }
  return e;
}

double GravitationalEnergy(const Engine& engine) {
  const Particles& p = engine.particles();
  const Vec3 g = engine.options().gravity;
  double e = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) e -= Dot(g, p.position[i]) / p.inv_mass[i];
  return e;
}

Vec3 LinearMomentum(const Engine& engine) {
  const Particles& p = engine.particles();
  Vec3 m;
  for (std::size_t i = 0; i < p.size(); ++i) m += p.velocity[i] / p.inv_mass[i];
  return m;
}

long ActiveContactCount(const Engine& engine) {
  long n = 0;
  const ContactList& c = engine.contacts();
  for (std::size_t k = 0; k < c.size(); ++k) n += c.active[k];
  return n;
}

double ContactsPerParticle(const Engine& engine) {
  const std::size_t n = engine.particles().size();
  return n == 0 ? 0.0 : 2.0 * static_cast<double>(ActiveContactCount(engine)) / n;
}

Coordination CoordinationInSphere(const Engine& engine, const Vec3& center, double radius) {
  const Particles& p = engine.particles();
  const ContactList& c = engine.contacts();
  const double r2 = radius * radius;
  Coordination out;
  for (std::size_t i = 0; i < p.size(); ++i) {
    out.balls += SquaredNorm(p.position[i] - center) <= r2;
  }
  for (std::size_t k = 0; k < c.size(); ++k) {
    if (!c.active[k]) continue;
    const std::int32_t i = c.first[k], j = c.second[k];
    const Vec3 d = p.position[j] - p.position[i];
    const double dist = Norm(d);
    const double overlap = p.radius[i] + p.radius[j] - dist;
    const Vec3 point = p.position[i] + d * ((p.radius[i] - 0.5 * overlap) / dist);
    out.contacts += SquaredNorm(point - center) <= r2;
  }
  out.number = out.balls > 0 ? 2.0 * static_cast<double>(out.contacts) / out.balls : 0.0;
  return out;
}

double SphereIntersectionVolume(double r1, double r2, double d) {
  if (d >= r1 + r2) return 0.0;
  const double r_small = std::min(r1, r2);
  if (d <= std::fabs(r1 - r2)) return 4.0 / 3.0 * kPi * r_small * r_small * r_small;
  // Lens volume (two spherical caps), e.g. Weisstein, "Sphere-Sphere Intersection".
  const double s = r1 + r2 - d;
  return kPi * s * s * (d * d + 2.0 * d * (r1 + r2) - 3.0 * (r1 - r2) * (r1 - r2)) / (12.0 * d);
}

double PorosityInSphere(const Engine& engine, const Vec3& center, double radius) {
  const Particles& p = engine.particles();
  double solid = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    solid += SphereIntersectionVolume(radius, p.radius[i], Norm(p.position[i] - center));
  }
  return 1.0 - solid / (4.0 / 3.0 * kPi * radius * radius * radius);
}

double SolidVolume(const Engine& engine) {
  const Particles& p = engine.particles();
  double v = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) v += 4.0 / 3.0 * kPi * std::pow(p.radius[i], 3);
  return v;
}

double OverlapVolume(const Engine& engine) {
  const Particles& p = engine.particles();
  double v = 0.0;
  ForEachListedPair(
      engine, [&](double ri, double rj, double d) { v += SphereIntersectionVolume(ri, rj, d); });
  // A cap of height h of a sphere of radius r: pi h^2 (3 r - h) / 3. The lateral wall's
  // curvature (radius ~14 x the largest sphere's) changes a cap by well under its own size.
  auto cap = [](double r, double h) { return h > 0.0 ? kPi * h * h * (3.0 * r - h) / 3.0 : 0.0; };
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (const PlaneWall& w : engine.planes()) {
      const WallContactGeometry g = w.Probe(p.position[i], p.radius[i]);
      if (g.in_reach) v += cap(p.radius[i], std::min(g.overlap, 2.0 * p.radius[i]));
    }
    for (const CylinderWall& w : engine.cylinders()) {
      const WallContactGeometry g = w.Probe(p.position[i], p.radius[i]);
      v += cap(p.radius[i], std::min(g.overlap, 2.0 * p.radius[i]));
    }
  }
  return v;
}

double MeanContactForce(const Engine& engine) {
  const ContactList& c = engine.contacts();
  double sum = 0.0;
  long n = 0;
  for (std::size_t k = 0; k < c.size(); ++k) {
    if (!c.active[k]) continue;
    sum += Norm(c.force(k));
    ++n;
  }
  return n > 0 ? sum / n : 0.0;
}

double UnbalancedForceRatio(const Engine& engine) {
  const double contact = MeanContactForce(engine);
  if (contact <= 0.0) return 0.0;
  const Particles& p = engine.particles();
  double sum = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) sum += Norm(p.force[i]);
  return sum / p.size() / contact;
}

BondLoads LargestBondLoads(const Engine& engine) {
  const Particles& p = engine.particles();
  const ContactList& c = engine.contacts();
  BondLoads loads;
  for (std::size_t k = 0; k < c.size(); ++k) {
    if (!c.bonded[k]) continue;
    ++loads.intact;
    const Vec3 d = p.position[c.second[k]] - p.position[c.first[k]];
    const Vec3 n = d / Norm(d);
    const Vec3 force = c.force(k);  // on the first particle: a pull apart points along +n
    const double tension = Dot(force, n);
    loads.max_tension = std::max(loads.max_tension, tension);
    loads.max_shear = std::max(loads.max_shear, Norm(force - n * tension));
  }
  return loads;
}

}  // namespace triaxcal::kernel
