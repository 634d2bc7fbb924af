#include "kernel/measure/packing_structure.h"

#include <algorithm>
#include <cmath>

#include "kernel/core/constants.h"
#include "kernel/core/error.h"

namespace triaxcal::kernel {
namespace {

// Points of a cubic grid inside the unit ball, cell centres of a side-n grid over [-1, 1]^3.
std::vector<Vec3> UnitBallGrid(int n) {
  std::vector<Vec3> points;
  for (int a = 0; a < n; ++a) {
    for (int b = 0; b < n; ++b) {
      for (int c = 0; c < n; ++c) {
        const Vec3 u(2.0 * (a + 0.5) / n - 1.0, 2.0 * (b + 0.5) / n - 1.0,
                     2.0 * (c + 0.5) / n - 1.0);
        if (SquaredNorm(u) <= 1.0) points.push_back(u);
      }
    }
  }
  return points;
}

}  // namespace

PackingStructure MeasurePackingStructure(const Engine& engine,
                                         const PackingStructureOptions& options,
                                         const SampleWalls& walls) {
  RequirePositive("shell_width", options.shell_width);
  RequireInRange("profile_height_fraction", options.profile_height_fraction, 1e-3, 1.0);
  RequireNonNegative("core_margin_diameters", options.core_margin_diameters);
  RequireInRange("quadrature_side", options.quadrature_side, 2, 200);

  const Particles& p = engine.particles();
  const double zb = engine.planes()[walls.bottom].point.z;
  const double zt = engine.planes()[walls.top].point.z;
  const double wall_radius = engine.cylinders()[walls.lateral].radius;
  const double height = zt - zb;
  PackingStructure out;
  out.porosity = SamplePorosity(engine, walls);

  double diameter_sum = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) diameter_sum += 2.0 * p.radius[i];
  out.mean_diameter = p.size() > 0 ? diameter_sum / p.size() : 0.0;
  out.core_margin = options.core_margin_diameters * out.mean_diameter;

  // Regions: the profile band's shells and the core.
  const double band_half = 0.5 * options.profile_height_fraction * height;
  const double z_mid = 0.5 * (zb + zt);
  const double w = options.shell_width;
  const int shells = std::max(1, static_cast<int>(std::ceil(wall_radius / w - 1e-9)));
  const double core_radius = wall_radius - out.core_margin;
  const double core_zmin = zb + out.core_margin, core_zmax = zt - out.core_margin;
  const bool has_core = core_radius > 0.0 && core_zmax > core_zmin;
  std::vector<double> shell_solid(shells, 0.0);
  double core_solid = 0.0;

  const std::vector<Vec3> grid = UnitBallGrid(options.quadrature_side);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 c = p.position[i];
    const double r = p.radius[i];
    const bool in_band = c.z + r > z_mid - band_half && c.z - r < z_mid + band_half;
    const bool near_core = has_core && c.z + r > core_zmin && c.z - r < core_zmax &&
                           std::hypot(c.x, c.y) - r < core_radius;
    if (!in_band && !near_core) continue;
    const double share = 4.0 / 3.0 * kPi * r * r * r / static_cast<double>(grid.size());
    for (const Vec3& u : grid) {
      const Vec3 q = c + u * r;
      const double rho = std::hypot(q.x, q.y);
      if (in_band && std::fabs(q.z - z_mid) < band_half && rho < wall_radius) {
        const int k = std::min(shells - 1, static_cast<int>((wall_radius - rho) / w));
        shell_solid[k] += share;
      }
      if (near_core && rho < core_radius && q.z > core_zmin && q.z < core_zmax) {
        core_solid += share;
      }
    }
  }
  const double band_height = 2.0 * band_half;
  for (int k = 0; k < shells; ++k) {
    const double outer = wall_radius - k * w;
    const double inner = std::max(0.0, wall_radius - (k + 1) * w);
    const double volume = kPi * (outer * outer - inner * inner) * band_height;
    PorosityShell shell;
    shell.distance_from_wall_min = k * w;
    shell.distance_from_wall_max = wall_radius - inner;
    shell.porosity = 1.0 - shell_solid[k] / volume;
    out.radial_profile.push_back(shell);
  }
  out.porosity_core =
      has_core ? 1.0 - core_solid / (kPi * core_radius * core_radius * (core_zmax - core_zmin))
               : NAN;

  // Contacts: coordination and fabric over the active particle-particle contacts.
  const ContactList& list = engine.contacts();
  std::vector<int> degree(p.size(), 0);
  std::array<double, 9> fabric{}, core_fabric{};
  long core_contacts = 0;
  for (std::size_t k = 0; k < list.size(); ++k) {
    if (!list.active[k]) continue;
    const std::int32_t i = list.first[k], j = list.second[k];
    ++degree[i];
    ++degree[j];
    ++out.contacts;
    const Vec3 d = p.position[j] - p.position[i];
    const Vec3 n = d / Norm(d);
    const double v[3] = {n.x, n.y, n.z};
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) fabric[3 * a + b] += v[a] * v[b];
    }
    const Vec3 mid = (p.position[i] + p.position[j]) * 0.5;
    if (has_core && std::hypot(mid.x, mid.y) < core_radius && mid.z > core_zmin &&
        mid.z < core_zmax) {
      ++core_contacts;
      for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) core_fabric[3 * a + b] += v[a] * v[b];
      }
    }
  }
  if (core_contacts > 0) {
    out.fabric_deviator_axial_core =
        (core_fabric[8] - 0.5 * (core_fabric[0] + core_fabric[4])) / core_contacts;
  }
  long n0 = 0, n1 = 0;
  for (const int d : degree) {
    n0 += d == 0;
    n1 += d == 1;
  }
  out.rattlers = n0 + n1;
  const double particles = static_cast<double>(p.size());
  out.coordination_whole_sample = particles > 0 ? 2.0 * out.contacts / particles : 0.0;
  const double mechanical = particles - static_cast<double>(n0 + n1);
  out.coordination_without_rattlers =
      mechanical > 0 ? (2.0 * out.contacts - static_cast<double>(n1)) / mechanical : 0.0;
  if (out.contacts > 0) {
    for (double& f : fabric) f /= static_cast<double>(out.contacts);
  }
  out.fabric = fabric;
  out.fabric_deviator_axial = fabric[8] - 0.5 * (fabric[0] + fabric[4]);
  return out;
}

}  // namespace triaxcal::kernel
