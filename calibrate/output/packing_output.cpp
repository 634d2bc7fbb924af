#include "calibrate/output/packing_output.h"

#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "calibrate/distributed/output_role.h"
#include "calibrate/output/run_outputs.h"
#include "kernel/state/packing_formats.h"
#include "kernel/state/packing_io.h"

namespace triaxcal::calibrate {

nlohmann::ordered_json WallsJson(double lateral_radius, double bottom_z, double top_z) {
  nlohmann::ordered_json walls;
  walls["format"] = kWallsFormat;
  walls["lateral_radius_mm"] = lateral_radius * 1000.0;
  walls["bottom_z_mm"] = bottom_z * 1000.0;
  walls["top_z_mm"] = top_z * 1000.0;
  walls["height_mm"] = (top_z - bottom_z) * 1000.0;
  return walls;
}

void WritePackingFiles(const std::string& dir, const kernel::Packing& packing) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) throw std::runtime_error("cannot create " + dir + ": " + error.message());
  const std::filesystem::path folder(dir);
  nlohmann::ordered_json walls =
      WallsJson(packing.cylinder_radius, packing.bottom_z, packing.top_z);
  walls["particles"] = packing.radii.size();
  walls["porosity"] = packing.porosity;
  walls["particle_density_kg_m3"] = packing.particle_density;
  walls["confining_kPa"] = packing.confining_stress / 1000.0;
  WriteFilesAtomically({
      {(folder / "packing.data").string(), kernel::LiggghtsDataText(packing)},
      {(folder / "packing.csv").string(), kernel::PackingCsvText(packing)},
      {(folder / "packing_yade.txt").string(), kernel::YadeText(packing)},
      {(folder / "packing.walls.json").string(), walls.dump(2) + "\n"},
  });
  if (distributed::ThisThreadWritesOutputs()) {
    kernel::SavePacking((folder / "packing.triaxcal").string(), packing);
  }
}

std::function<void(const kernel::Packing&)> PackingWriter(const std::string& dir) {
  return [dir](const kernel::Packing& packing) { WritePackingFiles(dir, packing); };
}

}  // namespace triaxcal::calibrate
