// Packings exchanged with other DEM codes, so that triaxcal can shear a sample another code made
// (a cross-code check on the very same spheres) and hand its own consolidated samples on.
//
// Formats (every number in the text formats is written with %.17g, so a write followed by a read
// gives back the same doubles in SI; the csv's millimetres convert back to within an ulp):
//   liggghts_data  A LAMMPS/LIGGGHTS `write_data` file, atom_style granular, SI. The header's
//                  "N atoms" line gives the count; the "Atoms" section has one line per sphere,
//                  `id type diameter density x y z [ix iy iz]` (image flags, if present, must be
//                  0: the box is not periodic). Every other section (Velocities, ...) is
//                  skipped. Spheres are taken in id order. It is the only format with a density.
//   csv            Header `x_mm,y_mm,z_mm,radius_mm`, then one sphere per line, millimetres.
//   yade_text      What YADE's `export.text` writes: `x y z r` in metres, one sphere a line;
//                  lines starting with '#' (its "#format x_y_z_r" header) are comments.
//   triaxcal       The project's binary packing (kernel/state/packing_io.h): exact doubles, with
//                  the walls, the density and how the sample was made.
//
// Reading never guesses: a truncated, empty or inconsistent file is a ConfigError whose message
// starts "<path> line <n>: " (binary files: "<path> particle <k>: "), raised before the caller
// writes anything. ReadPackingForTest() also checks the spheres against the radius bounds, the
// walls and each other (PackingChecks).
#pragma once

#include <string>
#include <vector>

#include "kernel/protocol/sample_preparation.h"

namespace triaxcal::kernel {

enum class PackingFormat { kLiggghtsData, kCsv, kYadeText, kTriaxcal };

// "liggghts_data", "csv", "yade_text", "triaxcal".
std::string PackingFormatName(PackingFormat format);
// The format of a name above; false for any other name.
bool PackingFormatFromName(const std::string& name, PackingFormat* format);
// Every format's name, for error messages: "liggghts_data, csv, yade_text, triaxcal".
std::string PackingFormatNames();

// What a packing file holds, as read, in the file's coordinates (SI).
struct PackingFileContents {
  std::vector<Vec3> positions;  // m
  std::vector<double> radii;    // m
  // Where each sphere was read: a line number (text formats) or a particle index (binary), for
  // messages that name the sphere.
  std::vector<long> locations;
  std::string location_word = "line";  // "line" or "particle"
  // The file's particle density, kg/m^3; 0 when the format has none (csv, yade_text).
  double density = 0.0;
  // The binary format carries its walls (m); the text formats do not.
  bool has_walls = false;
  double cylinder_radius = 0.0, bottom_z = 0.0, top_z = 0.0;
};

// Reads a file. Throws ConfigError "<path> line <n>: <problem>" for a missing, empty, truncated
// or malformed file, a count that does not match the spheres found, a non-finite or non-numeric
// field, a radius <= 0, or (liggghts_data) repeated ids, non-zero image flags or mixed densities.
PackingFileContents ReadPackingFile(const std::string& path, PackingFormat format);

// The walls a packing is sheared in: a cylinder around the z axis and two platens, m.
struct PackingWalls {
  double lateral_radius = 0.0;
  double bottom_z = 0.0;
  double top_z = 0.0;
};

// The walls at the spheres' extent: lateral radius = max sqrt(x^2 + y^2) + r, platens at
// min (z - r) and max (z + r).
PackingWalls WallsAtExtent(const std::vector<Vec3>& positions, const std::vector<double>& radii);

// What a packing read for a test must satisfy.
struct PackingChecks {
  // Radius bounds, m (the job's sample.radius_min_mm / radius_max_mm).
  double radius_min = 0.0;
  double radius_max = 0.0;
  // A radius may lie this fraction outside the bounds: a file written with 6 significant digits,
  // or in mm with 3 decimals, rounds a bound by far less than this.
  double radius_tolerance = 1e-3;
  // Largest overlap of two spheres, or of a sphere with a wall, as a fraction of the smaller
  // radius. A packing consolidated at a few hundred kPa with kn ~ 1e5 N/m overlaps by ~1 % of a
  // radius; 5 % is far beyond that and marks a file that does not hold a consolidated packing.
  double overlap_limit = 0.05;
};

// How a read packing is placed in triaxcal's frame.
struct PackingPlacement {
  // Walls in the file's coordinates (after re-centring, for the lateral radius); false: the
  // file's own walls (triaxcal format) or else WallsAtExtent().
  bool walls_given = false;
  PackingWalls walls;
  // Shift x and y so that the middle of the spheres' extent in x and in y lies on the z axis
  // (before the walls are placed). Off by default: a file from another code is usually centred
  // already, and moving it against its given walls would change the sample.
  bool recentre = false;
};

// Reads `path`, places it (re-centres, walls) and checks it (PackingChecks: radius bounds, pair
// overlaps, every sphere inside the walls), then shifts z so that the bottom platen lies at z = 0
// (triaxcal's frame: fields_output.h) and fills a Packing with `density` (kg/m^3; the caller
// chooses between the file's and the job's), the walls and its porosity (also in
// porosity_generated: the porosity as read). Throws ConfigError as ReadPackingFile does, with the
// line of the offending sphere.
Packing ReadPackingForTest(const std::string& path, PackingFormat format,
                           const PackingChecks& checks, const PackingPlacement& placement,
                           double density, PackingFileContents* contents_out = nullptr);

// The porosity of spheres in a cylinder of radius r between two platens (1 - solid / volume),
// the spheres' overlaps not subtracted (that needs their contacts: a run measures a packing it
// reads with them, kernel/protocol/cylindrical_sample.h SamplePorosity).
double PackingPorosity(const Packing& packing);

// File contents in the text formats ("\n" line ends, %.17g numbers). The liggghts_data file
// has one atom type and a box one sphere diameter beyond the walls; image flags 0.
std::string LiggghtsDataText(const Packing& packing);
std::string PackingCsvText(const Packing& packing);
std::string YadeText(const Packing& packing);

}  // namespace triaxcal::kernel
