#include "calibrate/lab/lab_writer.h"

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <system_error>
#include <vector>

#include "calibrate/io/output_files.h"
#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

namespace fs = std::filesystem;
using nlohmann::ordered_json;

// 12 significant digits: a value scaled by 100 or 1000 on import prints as the lab wrote it
// (0.0123 x 100 -> "1.23", not 1.2300000000000002), and no logger resolves more.
std::string Cell(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.12g", value);
  return text;
}

ordered_json NullOr(const std::optional<double>& value) {
  return value ? ordered_json(*value) : ordered_json(nullptr);
}

// The columns the test has, in format order.
std::vector<LabCurveColumn> PresentColumns(const LabTest& test) {
  std::vector<LabCurveColumn> present;
  for (const LabCurveColumn& column : LabCurveColumns()) {
    if (!(test.*column.curve).empty()) present.push_back(column);
  }
  return present;
}

}  // namespace

LabTestTexts FormatLabTest(const LabTest& test) {
  const std::vector<LabCurveColumn> columns = PresentColumns(test);
  ordered_json described = ordered_json::object();
  for (const LabCurveColumn& column : columns) {
    const auto it = test.columns.find(column.name);
    TRIAXCAL_CHECK(it != test.columns.end());
    described[column.name] = it->second;
  }
  TRIAXCAL_CHECK(described.size() == test.columns.size());

  const ordered_json metadata = {
      {"format", kLabTestFormat},
      {"test_id", test.test_id},
      {"data_set", test.data_set},
      {"material", test.material},
      {"test_type", test.test_type},
      {"drainage", DrainageName(test.drainage)},
      {"curve_file", test.test_id + ".csv"},
      {"columns", described},
      {"confining_kPa", test.confining_kPa},
      {"mean_effective_initial_kPa", test.mean_effective_initial_kPa},
      {"void_ratio_initial", NullOr(test.void_ratio_initial)},
      {"dry_density_g_cm3", NullOr(test.dry_density_g_cm3)},
      {"relative_density_pct", NullOr(test.relative_density_pct)},
      {"density_note", test.density_note},
      {"specific_gravity", NullOr(test.specific_gravity)},
      {"specific_gravity_note", test.specific_gravity_note},
      {"specimen_preparation", test.specimen_preparation ? ordered_json(*test.specimen_preparation)
                                                         : ordered_json(nullptr)},
      {"source", test.source},
      {"source_file", test.source_file},
      {"source_sha256", test.source_sha256},
      {"licence", test.licence},
      {"attribution", test.attribution},
      {"notes", test.notes},
      {"conversion", test.conversion}};

  LabTestTexts texts;
  texts.metadata_json = metadata.dump(2) + "\n";
  for (std::size_t c = 0; c < columns.size(); ++c) {
    texts.curve_csv += (c == 0 ? "" : ",") + std::string(columns[c].name);
  }
  texts.curve_csv += "\n";
  const std::size_t rows = test.axial_strain_pct.size();
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t c = 0; c < columns.size(); ++c) {
      const std::vector<double>& values = test.*columns[c].curve;
      TRIAXCAL_CHECK(values.size() == rows);
      texts.curve_csv += (c == 0 ? "" : ",") + Cell(values[r]);
    }
    texts.curve_csv += "\n";
  }
  return texts;
}

std::string WriteLabTest(const LabTest& test, const std::string& dir, bool replace) {
  const LabTestTexts texts = FormatLabTest(test);
  const fs::path metadata_path = fs::path(dir) / (test.test_id + ".json");
  const fs::path curve_path = fs::path(dir) / (test.test_id + ".csv");
  // The loader's own rules, on the texts, before a byte is written.
  ParseLabTest(metadata_path.string(), texts.metadata_json, texts.curve_csv);

  std::error_code error;
  if (fs::exists(dir, error) && !fs::is_directory(dir, error)) {
    throw ConfigError(dir + ": exists and is not a folder");
  }
  if (!replace) {
    for (const fs::path& path : {metadata_path, curve_path}) {
      if (fs::exists(path, error)) {
        throw ConfigError(path.string() +
                          ": exists (choose another test id or folder, or overwrite it with "
                          "--replace)");
      }
    }
  }
  const bool created = !fs::exists(dir, error);
  if (created && !fs::create_directories(dir, error)) {
    throw ConfigError(dir + ": cannot create the folder: " + error.message());
  }
  try {
    WriteFilesAtomically({{curve_path.string(), texts.curve_csv}});
    WriteFilesAtomically({{metadata_path.string(), texts.metadata_json}});
  } catch (...) {
    std::error_code ignored;
    if (!replace) fs::remove(curve_path, ignored);  // a new pair: no half of it stays
    if (created) fs::remove(dir, ignored);          // removes only an empty folder
    throw;
  }
  return metadata_path.string();
}

}  // namespace triaxcal::calibrate
