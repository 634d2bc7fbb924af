// A user's own triaxial test, as a lab logger or a spreadsheet exports it, turned into a LabTest
// (calibrate/lab/lab_data.h) that `triaxcal calibrate` and `predict` can fit: the columns picked by
// name, scaled to the format's units (%, kPa), the sign of volumetric strain made compression
// positive, and checked row by row. Only what a calibration needs is required (the curve, the
// drainage and the confining stress); provenance and licence are optional and left as
// kPrivateNotStated, for private data. `triaxcal import-lab` is the command around it.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "calibrate/lab/lab_data.h"

namespace triaxcal::calibrate {

enum class StrainUnit { kPercent, kFraction };                // 1 % = 0.01
enum class StressUnit { kKilopascal, kMegapascal, kPascal };  // of the source's stress columns

struct LabImportSpec {
  // --- The source file ---
  std::string source_path;
  char delimiter = ',';
  int skip_lines = 0;  // lines before the header (a logger's preamble)
  // Format column (axial_strain_pct, ...; LabCurveColumns) -> the source header's column name.
  std::map<std::string, std::string> column_of;
  StrainUnit strain_unit = StrainUnit::kPercent;     // axial and volumetric strain columns
  StressUnit stress_unit = StressUnit::kKilopascal;  // deviator, pore pressure, mean stress
  bool dilation_positive = false;  // the source's volumetric strain has dilation positive

  // --- The test ---
  std::string test_id;  // also the file names: letters, digits, '.', '_', '-'
  std::optional<Drainage> drainage;
  std::optional<double> confining_kPa;
  std::optional<double> mean_effective_initial_kPa;
  std::optional<double> void_ratio;
  std::optional<double> relative_density_pct;
  std::optional<double> dry_density_g_cm3;
  std::optional<double> specific_gravity;
  // Optional metadata; empty = not stated (data/lab/README.md defaults).
  std::string data_set, material, specimen_preparation, source, licence, attribution;
  std::vector<std::string> notes;
};

// The test described by `spec`, its curve read from `source_text` (the bytes of
// spec.source_path). Throws ConfigError "import-lab ..." naming the option, the column, the
// line and the value for: a missing --test-id, --drainage or --confining-kPa; a test id unfit
// for a file name; a required mapping missing (axial strain and deviator always, volumetric
// strain for a drained test, excess pore pressure for an undrained one); a mapping naming a
// column the header lacks, or a column mapped twice; a cell that is not a finite number;
// axial strain decreasing; fewer than 2 rows; a density that is not > 0 or a void ratio given
// both directly and by dry density and Gs. Plausibility doubts (a strain in % that stays below
// 0.5 %, as a fraction would; a deviator in kPa below 1 kPa or above 100 MPa; an excess pore
// pressure that does not start near 0) go to `warnings`, one line each.
LabTest ImportLabTest(const LabImportSpec& spec, const std::string& source_text,
                      std::vector<std::string>* warnings);

}  // namespace triaxcal::calibrate
