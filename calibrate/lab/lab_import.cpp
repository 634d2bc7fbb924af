#include "calibrate/lab/lab_import.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <system_error>
#include <utility>

#include "calibrate/io/input_file.h"
#include "calibrate/io/sha256.h"
#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

constexpr const char* kCommand = "import-lab";
const char* const kUtf8ByteOrderMark = "\xEF\xBB\xBF";

// Density of water, g/cm^3: e0 = Gs rho_w / rho_d - 1.
constexpr double kWaterDensity_g_cm3 = 1.0;
// --void-ratio and the e0 of --dry-density-g-cm3 with --specific-gravity may differ by this
// much (the rounding of values copied from a lab sheet) before they count as a contradiction.
constexpr double kVoidRatioAgreement = 0.01;

// The plausibility limits behind the warnings (ImportLabTest in the header).
constexpr double kSmallestLikelyFinalStrainPct = 0.5;   // a test sheared to less is rare
constexpr double kLargestLikelyFinalStrainPct = 50.0;   // beyond it, the specimen is gone
constexpr double kSmallestLikelyPeakDeviatorKPa = 1.0;  // below: likely MPa read as kPa
constexpr double kLargestLikelyPeakDeviatorKPa = 1e5;   // above (100 MPa): likely Pa
constexpr double kPorePressureStartTolerance = 0.05;    // of confining_kPa, at least 1 kPa

enum class Quantity { kStrain, kStress, kDimensionless };

Quantity QuantityOf(const std::string& column) {
  if (column == "axial_strain_pct" || column == "volumetric_strain_pct") return Quantity::kStrain;
  if (column == "void_ratio") return Quantity::kDimensionless;
  return Quantity::kStress;
}

const char* StrainUnitName(StrainUnit unit) {
  return unit == StrainUnit::kFraction ? "fraction" : "pct";
}

const char* StressUnitName(StressUnit unit) {
  switch (unit) {
    case StressUnit::kMegapascal:
      return "MPa";
    case StressUnit::kPascal:
      return "Pa";
    case StressUnit::kKilopascal:
      break;
  }
  return "kPa";
}

// Factor from the source's unit to the format's (%, kPa), and the words for the conversion
// notes ("" when none).
std::pair<double, std::string> Scale(const LabImportSpec& spec, Quantity quantity) {
  if (quantity == Quantity::kStrain && spec.strain_unit == StrainUnit::kFraction) {
    return {100.0, "fraction x 100 = %"};
  }
  if (quantity == Quantity::kStress && spec.stress_unit == StressUnit::kMegapascal) {
    return {1000.0, "MPa x 1000 = kPa"};
  }
  if (quantity == Quantity::kStress && spec.stress_unit == StressUnit::kPascal) {
    return {0.001, "Pa / 1000 = kPa"};
  }
  return {1.0, ""};
}

// Spaces, tabs and a pair of double quotes around a cell (spreadsheets quote headers).
std::string Trim(const std::string& text) {
  const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r'; };
  std::size_t begin = 0, end = text.size();
  while (begin < end && blank(text[begin])) ++begin;
  while (end > begin && blank(text[end - 1])) --end;
  if (end - begin >= 2 && text[begin] == '"' && text[end - 1] == '"') {
    ++begin;
    --end;
    while (begin < end && blank(text[begin])) ++begin;
    while (end > begin && blank(text[end - 1])) --end;
  }
  return text.substr(begin, end - begin);
}

std::vector<std::string> Split(const std::string& text, char separator) {
  std::vector<std::string> pieces;
  std::size_t start = 0;
  while (true) {
    const std::size_t at = text.find(separator, start);
    pieces.push_back(text.substr(start, at == std::string::npos ? at : at - start));
    if (at == std::string::npos) return pieces;
    start = at + 1;
  }
}

std::string Quoted(const std::string& text) { return "'" + CutForMessage(text) + "'"; }

std::string JoinQuoted(const std::vector<std::string>& items) {
  std::string joined;
  for (const std::string& item : items) joined += (joined.empty() ? "" : ", ") + Quoted(item);
  return CutForMessage(joined);
}

std::string MapOption(const std::string& column, const std::string& source_column) {
  return "--map " + column + "=" + source_column;
}

// A test id becomes two file names: no folders, no hidden files, nothing a shell must quote.
void CheckTestId(const std::string& id) {
  const bool fit =
      !id.empty() && id.size() <= 100 && id[0] != '.' &&
      std::all_of(id.begin(), id.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-';
      });
  if (!fit) {
    throw ConfigError(std::string(kCommand) + " --test-id " + Quoted(id) +
                      ": must be 1-100 letters, digits, '.', '_' or '-', not starting with '.' "
                      "(it names the files <id>.json and <id>.csv)");
  }
}

void CheckFinite(const std::string& option, const std::optional<double>& value, bool positive) {
  if (!value) return;
  if (!std::isfinite(*value) || (positive && !(*value > 0.0))) {
    throw ConfigError(std::string(kCommand) + " " + option + " " + FormatValue(*value) +
                      (positive ? ": must be a finite number > 0" : ": must be finite"));
  }
}

// The mappings a test of this drainage cannot do without.
void CheckRequiredMappings(const LabImportSpec& spec) {
  std::vector<std::string> required = {"axial_strain_pct", "deviator_kPa"};
  required.push_back(*spec.drainage == Drainage::kDrained ? "volumetric_strain_pct"
                                                          : "excess_pore_pressure_kPa");
  for (const std::string& column : required) {
    if (spec.column_of.count(column) == 0) {
      throw ConfigError(std::string(kCommand) + ": " + DrainageName(*spec.drainage) +
                        " test needs --map " + column + "=<column of " + spec.source_path + ">");
    }
  }
}

// Parses one cell as a complete, finite decimal number (the loader's rule).
double ParseNumber(const std::string& cell, const std::string& where, const std::string& what) {
  if (cell.empty()) throw ConfigError(where + ": " + what + " is empty");
  const char* begin = cell.data();
  const char* const end = cell.data() + cell.size();
  if (*begin == '+') ++begin;
  double value = 0.0;
  const auto [stop, error] = std::from_chars(begin, end, value);
  if (error != std::errc() || stop != end || !std::isfinite(value)) {
    throw ConfigError(where + ": " + what + " = " + Quoted(cell) + ": not a finite number");
  }
  return value;
}

struct MappedColumn {
  std::string column;         // format column
  std::string source_column;  // header name in the source
  std::size_t index = 0;      // 0-based position in the source's rows
  double scale = 1.0;
  std::vector<double> LabTest::*curve = nullptr;
};

// Finds each mapped column in the header; refuses a name the header lacks or has twice, and
// one source column mapped to two format columns.
std::vector<MappedColumn> BindColumns(const LabImportSpec& spec,
                                      const std::vector<std::string>& header,
                                      const std::string& header_where) {
  std::vector<MappedColumn> bound;
  std::map<std::string, std::string> target_of_source;
  for (const LabCurveColumn& format_column : LabCurveColumns()) {
    const auto it = spec.column_of.find(format_column.name);
    if (it == spec.column_of.end()) continue;
    const std::string& source_column = it->second;
    const std::string option = MapOption(format_column.name, source_column);
    const auto first = std::find(header.begin(), header.end(), source_column);
    if (first == header.end()) {
      throw ConfigError(std::string(kCommand) + " " + option + ": " + header_where +
                        " has no column " + Quoted(source_column) +
                        " (its columns: " + JoinQuoted(header) + ")");
    }
    if (std::find(first + 1, header.end(), source_column) != header.end()) {
      throw ConfigError(std::string(kCommand) + " " + option + ": " + header_where +
                        " has two columns named " + Quoted(source_column));
    }
    const auto [previous, inserted] = target_of_source.emplace(source_column, format_column.name);
    if (!inserted) {
      throw ConfigError(std::string(kCommand) + " " + option + ": column " + Quoted(source_column) +
                        " is already mapped to " + previous->second);
    }
    MappedColumn m;
    m.column = format_column.name;
    m.source_column = source_column;
    m.index = static_cast<std::size_t>(first - header.begin());
    m.scale = Scale(spec, QuantityOf(m.column)).first;
    if (m.column == "volumetric_strain_pct" && spec.dilation_positive) m.scale = -m.scale;
    m.curve = format_column.curve;
    bound.push_back(m);
  }
  return bound;
}

// Where e0 and the density come from, for density_note, and e0 derived from rho_d and Gs.
void SetDensity(const LabImportSpec& spec, LabTest* test) {
  test->void_ratio_initial = spec.void_ratio;
  test->relative_density_pct = spec.relative_density_pct;
  test->dry_density_g_cm3 = spec.dry_density_g_cm3;
  test->specific_gravity = spec.specific_gravity;
  std::vector<std::string> given;
  if (spec.void_ratio) given.push_back("void ratio (--void-ratio)");
  if (spec.relative_density_pct) given.push_back("relative density (--relative-density-pct)");
  if (spec.dry_density_g_cm3) given.push_back("dry density (--dry-density-g-cm3)");
  std::string note;
  for (const std::string& g : given) note += (note.empty() ? "" : ", ") + g;
  note = note.empty() ? "not stated (none given to triaxcal import-lab)"
                      : "given to triaxcal import-lab: " + note;
  if (spec.dry_density_g_cm3 && spec.specific_gravity) {
    const double derived =
        *spec.specific_gravity * kWaterDensity_g_cm3 / *spec.dry_density_g_cm3 - 1.0;
    if (!(derived > 0.0)) {
      throw ConfigError(std::string(kCommand) + " --dry-density-g-cm3 " +
                        FormatValue(*spec.dry_density_g_cm3) + " --specific-gravity " +
                        FormatValue(*spec.specific_gravity) + ": give e0 = Gs / rho_d - 1 = " +
                        FormatValue(derived) + ", not > 0 (is the dry density in g/cm^3?)");
    }
    if (!spec.void_ratio) {
      test->void_ratio_initial = derived;
      note += "; void ratio derived as e0 = Gs * 1 g/cm^3 / rho_d - 1 = " + FormatValue(derived);
    } else if (std::fabs(derived - *spec.void_ratio) > kVoidRatioAgreement) {
      throw ConfigError(std::string(kCommand) + " --void-ratio " + FormatValue(*spec.void_ratio) +
                        ": contradicts --dry-density-g-cm3 " +
                        FormatValue(*spec.dry_density_g_cm3) + " with --specific-gravity " +
                        FormatValue(*spec.specific_gravity) +
                        ", which give e0 = " + FormatValue(derived) + "; give one of the two");
    }
  }
  test->density_note = note;
  test->specific_gravity_note = spec.specific_gravity
                                    ? "given to triaxcal import-lab (--specific-gravity)"
                                    : "not stated (not given to triaxcal import-lab)";
}

std::string OrDefault(const std::string& value, const char* fallback) {
  return value.empty() ? fallback : value;
}

}  // namespace

LabTest ImportLabTest(const LabImportSpec& spec, const std::string& source_text,
                      std::vector<std::string>* warnings) {
  const std::string command = kCommand;
  if (spec.test_id.empty()) throw ConfigError(command + ": --test-id ID is required");
  CheckTestId(spec.test_id);
  if (!spec.drainage) {
    throw ConfigError(command + ": --drainage drained|undrained is required");
  }
  if (!spec.confining_kPa) {
    throw ConfigError(command +
                      ": --confining-kPa P is required (the effective confining stress at the "
                      "start of shearing, kPa)");
  }
  CheckFinite("--confining-kPa", spec.confining_kPa, true);
  CheckFinite("--mean-effective-initial-kPa", spec.mean_effective_initial_kPa, true);
  CheckFinite("--void-ratio", spec.void_ratio, true);
  CheckFinite("--relative-density-pct", spec.relative_density_pct, false);
  CheckFinite("--dry-density-g-cm3", spec.dry_density_g_cm3, true);
  CheckFinite("--specific-gravity", spec.specific_gravity, true);
  CheckRequiredMappings(spec);

  // --- Header ---
  std::string text = source_text;
  if (text.compare(0, 3, kUtf8ByteOrderMark) == 0) text.erase(0, 3);
  std::vector<std::string> lines = Split(text, '\n');
  if (!lines.empty() && lines.back().empty()) lines.pop_back();  // the final newline
  const std::size_t header_line = static_cast<std::size_t>(spec.skip_lines);
  if (header_line >= lines.size() || Trim(lines[header_line]).empty()) {
    throw ConfigError(command + " --skip-lines " + std::to_string(spec.skip_lines) + ": " +
                      spec.source_path + " has no header on line " +
                      std::to_string(header_line + 1) + " (" + std::to_string(lines.size()) +
                      " lines)");
  }
  std::vector<std::string> header;
  for (const std::string& cell : Split(lines[header_line], spec.delimiter)) {
    header.push_back(Trim(cell));
  }
  const std::string header_where = spec.source_path + ":" + std::to_string(header_line + 1);
  const std::vector<MappedColumn> mapped = BindColumns(spec, header, header_where);

  // --- Rows ---
  LabTest test;
  std::size_t last_data_line = header_line;
  for (std::size_t l = header_line + 1; l < lines.size(); ++l) {
    const std::string where = spec.source_path + ":" + std::to_string(l + 1);
    if (Trim(lines[l]).empty()) {
      // Trailing blank lines end the data; one with data after it is a second table.
      const bool only_blank_after =
          std::all_of(lines.begin() + static_cast<long>(l), lines.end(),
                      [](const std::string& line) { return Trim(line).empty(); });
      if (only_blank_after) break;
      throw ConfigError(command + ": " + where +
                        ": blank line inside the data (one table per file; cut the file there)");
    }
    const std::vector<std::string> cells = Split(lines[l], spec.delimiter);
    for (const MappedColumn& m : mapped) {
      const std::string what =
          "column " + Quoted(m.source_column) + " (" + MapOption(m.column, m.source_column) + ")";
      if (m.index >= cells.size()) {
        throw ConfigError(command + ": " + where + ": " + std::to_string(cells.size()) +
                          " cells, but " + what + " is cell " + std::to_string(m.index + 1));
      }
      const double value = ParseNumber(Trim(cells[m.index]), where, what);
      (test.*m.curve).push_back(value * m.scale);
    }
    const std::vector<double>& strain = test.axial_strain_pct;
    if (strain.size() >= 2 && strain.back() < strain[strain.size() - 2]) {
      throw ConfigError(command + ": " + where + ": axial strain (column " +
                        Quoted(spec.column_of.at("axial_strain_pct")) + ") decreases from " +
                        FormatValue(strain[strain.size() - 2]) + " % to " +
                        FormatValue(strain.back()) +
                        " %: the curve must be in loading order, axial strain non-decreasing "
                        "(unloading is not a monotonic triaxial test)");
    }
    last_data_line = l;
  }
  const std::size_t rows = test.axial_strain_pct.size();
  if (rows < 2) {
    throw ConfigError(command + ": " + spec.source_path + ": " + std::to_string(rows) +
                      " data rows after the header on line " + std::to_string(header_line + 1) +
                      ", a curve needs at least 2");
  }

  // --- Metadata ---
  const std::string source_name = std::filesystem::path(spec.source_path).filename().string();
  test.test_id = spec.test_id;
  test.data_set = OrDefault(spec.data_set, kPrivateDataSet);
  test.material = OrDefault(spec.material, kNotStated);
  test.test_type = "triaxial_compression";
  test.drainage = *spec.drainage;
  test.confining_kPa = *spec.confining_kPa;
  if (spec.mean_effective_initial_kPa) {
    test.mean_effective_initial_kPa = *spec.mean_effective_initial_kPa;
  } else if (!test.mean_effective_kPa.empty() && test.mean_effective_kPa.front() > 0.0) {
    test.mean_effective_initial_kPa = test.mean_effective_kPa.front();
  } else {
    test.mean_effective_initial_kPa = test.confining_kPa;
    test.notes.push_back(
        "mean_effective_initial_kPa = confining_kPa: isotropic consolidation assumed (no "
        "--mean-effective-initial-kPa and no mean_effective_kPa column given)");
  }
  SetDensity(spec, &test);
  if (!spec.specimen_preparation.empty()) test.specimen_preparation = spec.specimen_preparation;
  test.source = OrDefault(spec.source, kPrivateNotStated);
  test.source_file = source_name;
  // Of the bytes read, so that the raw file a curve came from can be told from another.
  test.source_sha256 = Sha256Hex(source_text);
  test.licence = OrDefault(spec.licence, kPrivateNotStated);
  test.attribution = OrDefault(spec.attribution, kPrivateNotStated);
  for (const std::string& note : spec.notes) test.notes.push_back(note);

  test.conversion.push_back("imported by triaxcal import-lab from " + source_name +
                            ": header on line " + std::to_string(header_line + 1) + ", " +
                            std::to_string(rows) + " data rows (lines " +
                            std::to_string(header_line + 2) + "-" +
                            std::to_string(last_data_line + 1) + "), every row kept, in order");
  for (const MappedColumn& m : mapped) {
    const Quantity quantity = QuantityOf(m.column);
    const std::string unit = quantity == Quantity::kStrain   ? StrainUnitName(spec.strain_unit)
                             : quantity == Quantity::kStress ? StressUnitName(spec.stress_unit)
                                                             : "dimensionless";
    std::string how = Scale(spec, quantity).second;
    if (m.column == "volumetric_strain_pct" && spec.dilation_positive) {
      how += std::string(how.empty() ? "" : ", ") +
             "sign flipped (the source has dilation positive; the format compression positive)";
    }
    test.columns[m.column] = "column " + Quoted(m.source_column) + " of " + source_name + " (" +
                             unit + ")" + (how.empty() ? "" : ", " + how);
    test.conversion.push_back(m.column + " = column " + Quoted(m.source_column) +
                              (how.empty() ? ", unchanged" : ", " + how));
  }

  // --- Plausibility: warnings, not errors (the data may be right) ---
  const double final_strain = test.axial_strain_pct.back();
  if (spec.strain_unit == StrainUnit::kPercent && final_strain < kSmallestLikelyFinalStrainPct) {
    warnings->push_back("axial strain ends at " + FormatValue(final_strain) +
                        " %: if the column is a fraction (0.01 = 1 %), add --strain-unit fraction");
  }
  if (spec.strain_unit == StrainUnit::kFraction && final_strain > kLargestLikelyFinalStrainPct) {
    warnings->push_back("axial strain ends at " + FormatValue(final_strain) +
                        " %: if the column is already in %, use --strain-unit pct");
  }
  const double peak = *std::max_element(test.deviator_kPa.begin(), test.deviator_kPa.end());
  if (peak < kSmallestLikelyPeakDeviatorKPa) {
    warnings->push_back("peak deviator " + FormatValue(peak) +
                        " kPa: if the column is in MPa, use --stress-unit MPa");
  }
  if (peak > kLargestLikelyPeakDeviatorKPa) {
    warnings->push_back("peak deviator " + FormatValue(peak) +
                        " kPa: if the column is in Pa, use --stress-unit Pa");
  }
  if (!test.excess_pore_pressure_kPa.empty()) {
    const double u0 = test.excess_pore_pressure_kPa.front();
    if (std::fabs(u0) > std::max(1.0, kPorePressureStartTolerance * test.confining_kPa)) {
      warnings->push_back("excess pore pressure starts at " + FormatValue(u0) +
                          " kPa, not 0: the format wants the rise since the start of shearing; "
                          "if the column is the absolute pore pressure, subtract its first "
                          "value (the back pressure) first");
    }
  }
  return test;
}

}  // namespace triaxcal::calibrate
