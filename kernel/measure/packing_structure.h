// How homogeneous and isotropic a cylindrical packing is: the porosity in shells from the axis to
// the lateral wall and in the core far from every wall, the coordination of the whole sample
// with and without rattlers, and the contact fabric. A sample whose wall layer is looser than
// the wall effect of a servo-compacted packing (and whose core is therefore denser than the
// global porosity says) shears stiffer and stronger than its porosity suggests; these numbers
// show it.
//
// Local porosities come from a fixed quadrature of each sphere's volume: a cubic grid of points
// in the unit ball (kQuadratureSide across a diameter, ~4,200 points for 20), scaled to the
// sphere, each point carrying an equal share of the sphere's exact volume. A region's solid is
// the sum over the points inside it: exact in the limit, and deterministic. At 20 points
// across, the grid spacing is a tenth of a radius (~0.11 mm for the paper's spheres): a shell of
// 0.5 mm is resolved to a few 1e-3 of porosity. Contact overlaps count twice (a few 1e-4 of the
// solid at servo stresses).
#pragma once

#include <array>
#include <vector>

#include "kernel/engine.h"
#include "kernel/protocol/cylindrical_sample.h"

namespace triaxcal::kernel {

struct PorosityShell {
  double distance_from_wall_min = 0.0;  // m, inner edge's distance is the larger one
  double distance_from_wall_max = 0.0;  // m
  double porosity = 0.0;
};

struct PackingStructureOptions {
  // The profile's shells, measured from the lateral wall inwards, m (the last one reaches the
  // axis).
  double shell_width = 0.5e-3;
  // The profile counts the middle fraction of the height only, away from the platens' layers.
  double profile_height_fraction = 0.6;
  // The core: farther than this many mean diameters from every wall.
  double core_margin_diameters = 4.0;
  // Points across a sphere's diameter in the volume quadrature.
  int quadrature_side = 20;
};

struct PackingStructure {
  double porosity = 0.0;       // whole sample between the walls (exact sphere volumes)
  double porosity_core = 0.0;  // farther than core_margin from every wall
  double core_margin = 0.0;    // m
  double mean_diameter = 0.0;  // m
  std::vector<PorosityShell> radial_profile;  // from the wall inwards
  // 2 x particle-particle contacts / particles.
  double coordination_whole_sample = 0.0;
  // Thornton's mechanical coordination number: particles with fewer than two particle
  // contacts (rattlers) left out, (2 C - N1) / (N - N0 - N1).
  double coordination_without_rattlers = 0.0;
  long rattlers = 0;  // particles with 0 or 1 particle-particle contact
  long contacts = 0;  // active particle-particle contacts
  // Fabric tensor phi_ij = <n_i n_j> over the active particle-particle contacts (trace 1), row
  // major, and its deviator's axial part phi_zz - (phi_xx + phi_yy) / 2: 0 when contacts lean
  // neither vertical nor horizontal; > 0 when they lean vertical.
  std::array<double, 9> fabric{};
  double fabric_deviator_axial = 0.0;
  // The same over the contacts whose midpoints lie in the core: the wall layers' own lean
  // (radial at the lateral wall, axial at the platens) left out.
  double fabric_deviator_axial_core = 0.0;
};

PackingStructure MeasurePackingStructure(const Engine& engine,
                                         const PackingStructureOptions& options = {},
                                         const SampleWalls& walls = SampleWalls());

}  // namespace triaxcal::kernel
