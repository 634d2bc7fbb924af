// The packing `triaxcal run` hands on: the consolidated sample just before shearing, in every
// format kernel/state/packing_formats.h reads, so that another code (LIGGGHTS, YADE) or a later
// triaxcal job (sample.packing_file) can shear the very same spheres. Like run_outputs, these
// writers convert SI to the output units; the walls go to a small JSON in mm.
//
// Layout, in a run's folder (<run>/packing/):
//   packing.data        LAMMPS/LIGGGHTS write_data, atom_style granular, SI
//                       (read_data in LIGGGHTS; triaxcal's "liggghts_data")
//   packing.csv         x_mm,y_mm,z_mm,radius_mm ("csv")
//   packing_yade.txt    x y z r in metres, YADE's export.text layout ("yade_text";
//                       ymport.text reads it)
//   packing.triaxcal    the binary packing of kernel/state/packing_io.h ("triaxcal"), with walls,
//                       density and how the sample was made
//   packing.walls.json  WallsJson below: the walls of that moment
// The sample axis is z, centred on x = y = 0, the bottom platen at z = 0. Text numbers are
// %.17g, so reading a file back gives the same spheres (csv: to an ulp of the mm conversion).
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "kernel/protocol/sample_preparation.h"

namespace triaxcal::calibrate {

inline constexpr const char* kWallsFormat = "triaxcal-walls/1";

// {"format", "lateral_radius_mm", "bottom_z_mm", "top_z_mm", "height_mm"} of walls given in m:
// the lateral wall is a cylinder around the z axis, the platens planes normal to z. Also written
// with every field snapshot (calibrate/output/fields_output.h: walls_<s>pct.json).
nlohmann::ordered_json WallsJson(double lateral_radius, double bottom_z, double top_z);

// Creates `dir` if needed and writes the files above into it (the text files atomically, then
// the binary one, itself written to .tmp and renamed). Throws std::runtime_error naming the file.
void WritePackingFiles(const std::string& dir, const kernel::Packing& packing);

// An on_consolidated callback for kernel::TriaxialOptions: WritePackingFiles(dir, packing).
std::function<void(const kernel::Packing&)> PackingWriter(const std::string& dir);

}  // namespace triaxcal::calibrate
