#include "calibrate/lab/lab_data.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <system_error>
#include <utility>

#include "calibrate/io/input_file.h"
#include "calibrate/job/config.h"
#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

using nlohmann::json;

// kPa per % of strain to MPa: 1 kPa / 1 % = 1e3 Pa / 1e-2 = 1e5 Pa = 0.1 MPa.
constexpr double kMpaPerKpaPerPct = 0.1;

const char* const kUtf8ByteOrderMark = "\xEF\xBB\xBF";

// The CSV columns this format knows, in the order of data/lab/README.md, and the LabTest curve
// each fills.
const char* const kAxialStrainColumn = "axial_strain_pct";
const char* const kDeviatorColumn = "deviator_kPa";
const char* const kVolumetricStrainColumn = "volumetric_strain_pct";
const char* const kExcessPorePressureColumn = "excess_pore_pressure_kPa";

// The range a column's values may take: a strain beyond 100 % or a stress beyond 10 GPa is
// not one (and 1e308 overflowed the interpolation and the moduli to inf).
constexpr double kMaxStrainPct = 100.0;
constexpr double kMaxStressKpa = 1e7;
constexpr double kMaxVoidRatio = 10.0;

struct ColumnBinding {
  LabCurveColumn column;
  double lo, hi;  // the values' range
};

const ColumnBinding kColumns[] = {
    {{kAxialStrainColumn, &LabTest::axial_strain_pct}, -kMaxStrainPct, kMaxStrainPct},
    {{kDeviatorColumn, &LabTest::deviator_kPa}, -kMaxStressKpa, kMaxStressKpa},
    {{kVolumetricStrainColumn, &LabTest::volumetric_strain_pct}, -kMaxStrainPct, kMaxStrainPct},
    {{kExcessPorePressureColumn, &LabTest::excess_pore_pressure_kPa},
     -kMaxStressKpa,
     kMaxStressKpa},
    {{"mean_effective_kPa", &LabTest::mean_effective_kPa}, -kMaxStressKpa, kMaxStressKpa},
    {{"void_ratio", &LabTest::void_ratio}, 0.0, kMaxVoidRatio},
};

// The binding of column `name`, or nullptr for an unknown column.
const ColumnBinding* FindColumn(const std::string& name) {
  for (const ColumnBinding& binding : kColumns) {
    if (name == binding.column.name) return &binding;
  }
  return nullptr;
}

std::string Join(const std::vector<std::string>& items) {
  std::string joined;
  for (const std::string& item : items) joined += (joined.empty() ? "" : ", ") + item;
  return joined;
}

std::string KnownColumnList() {
  std::vector<std::string> names;
  for (const ColumnBinding& binding : kColumns) names.push_back(binding.column.name);
  return Join(names);
}

std::string ReadFile(const std::string& path) { return ReadInputFile(path, "lab file"); }

// Splits on '\n', drops one trailing '\r' per line (CRLF files) and the empty piece after a
// final newline.
std::vector<std::string> SplitLines(const std::string& text) {
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(std::move(line));
    start = end + 1;
  }
  return lines;
}

std::vector<std::string> SplitCells(const std::string& line) {
  std::vector<std::string> cells;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    cells.push_back(line.substr(start, comma == std::string::npos ? comma : comma - start));
    if (comma == std::string::npos) return cells;
    start = comma + 1;
  }
}

// 1-based line of byte offset `byte` in text.
int LineOfOffset(const std::string& text, std::size_t byte) {
  byte = std::min(byte, text.size());
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + byte, '\n'));
}

// Line of the occurrence-th (0-based) `"key"` followed by optional spaces and ':' in a JSON
// text, or 0 if not found. nlohmann::json keeps no source positions; this recovers them for
// error messages.
int LineOfKey(const std::string& text, const std::string& key, int occurrence = 0) {
  const std::string quoted = json(key).dump();
  std::size_t pos = 0;
  while ((pos = text.find(quoted, pos)) != std::string::npos) {
    std::size_t after = pos + quoted.size();
    while (after < text.size() && std::isspace(static_cast<unsigned char>(text[after]))) ++after;
    if (after < text.size() && text[after] == ':' && occurrence-- == 0) {
      return LineOfOffset(text, pos);
    }
    pos += quoted.size();
  }
  return 0;
}

// Parses a JSON file, rejecting syntax errors and duplicate keys (nlohmann::json would keep the
// last silently) with the file and line.
json ParseJsonFile(const std::string& path, const std::string& text) {
  std::vector<std::set<std::string>> keys_per_object;
  std::map<std::string, int> seen_count;  // key -> occurrences so far, to find the line
  std::string duplicate;
  int duplicate_occurrence = 0;  // 0-based occurrence of `duplicate` in the text
  auto callback = [&](int /*depth*/, json::parse_event_t event, json& parsed) {
    if (event == json::parse_event_t::object_start) keys_per_object.emplace_back();
    if (event == json::parse_event_t::object_end) keys_per_object.pop_back();
    if (event == json::parse_event_t::key) {
      const std::string key = parsed.get<std::string>();
      const int occurrence = seen_count[key]++;
      if (!keys_per_object.back().insert(key).second && duplicate.empty()) {
        duplicate = key;
        duplicate_occurrence = occurrence;
      }
    }
    return true;
  };
  json document;
  try {
    document = json::parse(text, callback);
  } catch (const json::parse_error& error) {
    throw ConfigError(path + ":" + std::to_string(LineOfOffset(text, error.byte)) +
                      ": invalid JSON: " + CutForMessage(error.what()));
  } catch (const json::exception& error) {
    // out_of_range for a number beyond a double (1e999), reported without a position.
    throw ConfigError(path + ": " + DescribeJsonError(text, error));
  }
  if (!duplicate.empty()) {
    const int line = LineOfKey(text, duplicate, duplicate_occurrence);
    throw ConfigError(path + (line > 0 ? ":" + std::to_string(line) : "") + ": key '" + duplicate +
                      "' appears twice in one object");
  }
  return document;
}

// Reads the keys of one JSON object, each error naming file, line and key.
class JsonObjectReader {
 public:
  // Every key must be one of `known_keys`; each of `required_keys` must be present.
  JsonObjectReader(std::string path, std::string text, const json& object,
                   const std::vector<std::string>& known_keys,
                   const std::vector<std::string>& required_keys)
      : path_(std::move(path)), text_(std::move(text)), object_(object) {
    if (!object_.is_object()) throw ConfigError(path_ + ": top level must be a JSON object");
    for (const auto& item : object_.items()) {
      if (std::find(known_keys.begin(), known_keys.end(), item.key()) == known_keys.end()) {
        Fail(item.key(),
             "unknown key '" + CutForMessage(item.key()) + "' (known: " + Join(known_keys) + ")");
      }
    }
    for (const std::string& key : required_keys) {
      if (!object_.contains(key)) throw ConfigError(path_ + ": missing key '" + key + "'");
    }
  }

  bool Has(const std::string& key) const { return object_.contains(key); }

  // "path:line" of the key, or "path" when the line cannot be found.
  std::string Where(const std::string& key) const {
    const int line = LineOfKey(text_, key);
    return line > 0 ? path_ + ":" + std::to_string(line) : path_;
  }

  [[noreturn]] void Fail(const std::string& key, const std::string& reason) const {
    throw ConfigError(Where(key) + ": " + reason);
  }

  [[noreturn]] void FailValue(const std::string& key, const std::string& rule) const {
    Fail(key, key + " = " + CutForMessage(object_.at(key).dump()) + ": " + rule);
  }

  std::string String(const std::string& key) const {
    const json& value = object_.at(key);
    if (!value.is_string()) FailValue(key, "must be a string");
    return value.get<std::string>();
  }

  std::string NonEmptyString(const std::string& key) const {
    const std::string value = String(key);
    if (value.empty()) FailValue(key, "must be a non-empty string");
    return value;
  }

  std::optional<std::string> NullableString(const std::string& key) const {
    if (object_.at(key).is_null()) return std::nullopt;
    return NonEmptyString(key);
  }

  // Finite number; `positive` additionally requires > 0.
  double Number(const std::string& key, bool positive) const {
    const json& value = object_.at(key);
    if (!value.is_number()) FailValue(key, "must be a number");
    const double number = value.get<double>();
    if (!std::isfinite(number)) FailValue(key, "must be finite");
    if (number != 0.0 && std::fabs(number) < std::numeric_limits<double>::min()) {
      FailValue(key, "must be 0 or of magnitude at least 2.2e-308 (not subnormal)");
    }
    if (positive && !(number > 0.0)) FailValue(key, "must be > 0");
    return number;
  }

  std::optional<double> NullableNumber(const std::string& key, bool positive) const {
    if (object_.at(key).is_null()) return std::nullopt;
    return Number(key, positive);
  }

  // A number in [lo, hi] (in (0, hi] for lo = 0 with `positive`).
  double NumberIn(const std::string& key, double lo, double hi, bool positive = false) const {
    const double number = Number(key, positive);
    if (!(number >= lo && number <= hi)) {
      FailValue(key, "must be in " + std::string(positive ? "(" : "[") + FormatValue(lo) + ", " +
                         FormatValue(hi) + "]");
    }
    return number;
  }

  std::optional<double> NullableNumberIn(const std::string& key, double lo, double hi,
                                         bool positive = false) const {
    if (object_.at(key).is_null()) return std::nullopt;
    return NumberIn(key, lo, hi, positive);
  }

  std::vector<std::string> StringList(const std::string& key) const {
    const json& value = object_.at(key);
    if (!value.is_array()) FailValue(key, "must be an array of strings");
    std::vector<std::string> list;
    for (const json& item : value) {
      if (!item.is_string()) FailValue(key, "must be an array of strings");
      list.push_back(item.get<std::string>());
    }
    return list;
  }

  std::map<std::string, std::string> StringMap(const std::string& key) const {
    const json& value = object_.at(key);
    if (!value.is_object()) FailValue(key, "must be an object of strings");
    std::map<std::string, std::string> map;
    for (const auto& item : value.items()) {
      if (!item.value().is_string()) {
        Fail(item.key(), key + "." + CutForMessage(item.key()) + " = " +
                             CutForMessage(item.value().dump()) + ": must be a string");
      }
      map[item.key()] = item.value().get<std::string>();
    }
    return map;
  }

  void RequireEqual(const std::string& key, const std::string& expected) const {
    if (String(key) != expected) FailValue(key, "must be \"" + expected + "\"");
  }

 private:
  std::string path_;
  std::string text_;
  const json& object_;
};

// The metadata keys, in the order of data/lab/README.md.
const std::vector<std::string>& MetadataKeys() {
  static const std::vector<std::string> keys = {"format",
                                                "test_id",
                                                "data_set",
                                                "material",
                                                "test_type",
                                                "drainage",
                                                "curve_file",
                                                "columns",
                                                "confining_kPa",
                                                "mean_effective_initial_kPa",
                                                "void_ratio_initial",
                                                "dry_density_g_cm3",
                                                "relative_density_pct",
                                                "density_note",
                                                "specific_gravity",
                                                "specific_gravity_note",
                                                "specimen_preparation",
                                                "source",
                                                "source_file",
                                                "source_sha256",
                                                "licence",
                                                "attribution",
                                                "notes",
                                                "conversion"};
  return keys;
}

// The keys a calibration cannot do without: which curve to fit (curve_file, test_id to name it)
// and how to simulate the test (drainage, confining_kPa). A user's own test may give only these;
// the rest take the defaults of data/lab/README.md.
const std::vector<std::string>& CalibrationMinimumKeys() {
  static const std::vector<std::string> keys = {"format", "test_id", "drainage", "curve_file",
                                                "confining_kPa"};
  return keys;
}

// Reads the metadata into `test`. `columns_given` tells ReadCurve whether "columns" was present
// (when left out, it describes the CSV's own columns as not stated).
void ReadMetadata(const std::string& path, const std::string& text, LabMetadataKeys keys,
                  LabTest* test, bool* columns_given) {
  const json document = ParseJsonFile(path, text);
  const JsonObjectReader reader(
      path, text, document, MetadataKeys(),
      keys == LabMetadataKeys::kComplete ? MetadataKeys() : CalibrationMinimumKeys());
  // A key left out takes `fallback`; one given must satisfy the same rule as in a complete file.
  const auto text_or = [&reader](const std::string& key, const char* fallback) {
    return reader.Has(key) ? reader.NonEmptyString(key) : std::string(fallback);
  };
  const auto nullable_number = [&reader](const std::string& key, double lo, double hi,
                                         bool positive) {
    return reader.Has(key) ? reader.NullableNumberIn(key, lo, hi, positive) : std::nullopt;
  };
  const auto list_or_empty = [&reader](const std::string& key) {
    return reader.Has(key) ? reader.StringList(key) : std::vector<std::string>{};
  };

  reader.RequireEqual("format", kLabTestFormat);
  test->test_id = reader.NonEmptyString("test_id");
  test->data_set = text_or("data_set", kPrivateDataSet);
  test->material = text_or("material", kNotStated);
  if (reader.Has("test_type")) reader.RequireEqual("test_type", "triaxial_compression");
  test->test_type = "triaxial_compression";
  const std::string drainage = reader.String("drainage");
  if (drainage == "drained") {
    test->drainage = Drainage::kDrained;
  } else if (drainage == "undrained") {
    test->drainage = Drainage::kUndrained;
  } else {
    reader.FailValue("drainage", "must be \"drained\" or \"undrained\"");
  }
  const std::string curve_file = reader.NonEmptyString("curve_file");
  *columns_given = reader.Has("columns");
  if (*columns_given) test->columns = reader.StringMap("columns");
  // The stresses a job takes (test.confining_kPa); densities of minerals and soils.
  test->confining_kPa =
      reader.NumberIn("confining_kPa", kConfiningRangeKPa.lo, kConfiningRangeKPa.hi);
  // Left out: isotropic consolidation, p' = sigma3' at the start of shearing.
  test->mean_effective_initial_kPa =
      reader.Has("mean_effective_initial_kPa")
          ? reader.NumberIn("mean_effective_initial_kPa", kConfiningRangeKPa.lo,
                            kConfiningRangeKPa.hi)
          : test->confining_kPa;
  test->void_ratio_initial = nullable_number("void_ratio_initial", 0.0, kMaxVoidRatio, true);
  test->dry_density_g_cm3 = nullable_number("dry_density_g_cm3", 0.0, 25.0, true);
  test->relative_density_pct = nullable_number("relative_density_pct", -50.0, 150.0, false);
  test->density_note = text_or("density_note", kNotStated);
  test->specific_gravity = nullable_number("specific_gravity", 0.0, 25.0, true);
  test->specific_gravity_note = text_or("specific_gravity_note", kNotStated);
  test->specimen_preparation = reader.Has("specimen_preparation")
                                   ? reader.NullableString("specimen_preparation")
                                   : std::nullopt;
  test->source = text_or("source", kPrivateNotStated);
  test->source_file = text_or("source_file", kPrivateNotStated);
  test->source_sha256 = text_or("source_sha256", kPrivateNotStated);
  test->licence = text_or("licence", kPrivateNotStated);
  test->attribution = text_or("attribution", kPrivateNotStated);
  test->notes = list_or_empty("notes");
  test->conversion = list_or_empty("conversion");

  test->metadata_path = path;
  const std::filesystem::path curve(curve_file);
  test->curve_path = curve.is_absolute()
                         ? curve.string()
                         : (std::filesystem::path(path).parent_path() / curve).string();

  // That "columns" matches the CSV header is checked in ReadCurve; here only the names.
  for (const auto& item : test->columns) {
    if (FindColumn(item.first) == nullptr) {
      reader.Fail(item.first, "columns lists unknown column '" + item.first +
                                  "' (known: " + KnownColumnList() + ")");
    }
  }
}

// Parses one CSV cell as a complete, finite decimal number in the column's range; `where` is
// "file:line".
double ParseCell(const std::string& cell, const ColumnBinding& binding, const std::string& where) {
  const std::string column = binding.column.name;
  if (cell.empty()) throw ConfigError(where + ": " + column + " is empty");
  const char* begin = cell.data();
  const char* const end = cell.data() + cell.size();
  if (*begin == '+') ++begin;  // from_chars rejects a leading plus; the format allows it
  double value = 0.0;
  const auto [stop, error] = std::from_chars(begin, end, value);
  const std::string quoted = where + ": " + column + " = '" + CutForMessage(cell) + "': ";
  const std::string range = "[" + FormatValue(binding.lo) + ", " + FormatValue(binding.hi) + "]";
  if (error == std::errc::result_out_of_range) {
    throw ConfigError(quoted + "out of range of a double (must be in " + range + ")");
  }
  if (error != std::errc() || stop != end) throw ConfigError(quoted + "not a number");
  if (!std::isfinite(value)) throw ConfigError(quoted + "not a finite number");
  if (!(value >= binding.lo && value <= binding.hi))
    throw ConfigError(quoted + "must be in " + range);
  return value;
}

// Reads the curve text of test->curve_path. Without a "columns" key in the metadata
// (`columns_given` false) the header's columns are taken as described "not stated".
void ReadCurve(std::string text, bool columns_given, LabTest* test) {
  const std::string& path = test->curve_path;
  if (text.compare(0, 3, kUtf8ByteOrderMark) == 0) text.erase(0, 3);
  const std::vector<std::string> lines = SplitLines(text);
  if (lines.empty()) throw ConfigError(path + ": empty file, expected a header line");
  const std::string header_where = path + ":1";

  // Header: known, unique column names (each carries its unit).
  const std::vector<std::string> header = SplitCells(lines[0]);
  std::vector<std::vector<double>*> curves;
  std::vector<const ColumnBinding*> bindings;
  std::set<std::string> names;
  for (std::size_t c = 0; c < header.size(); ++c) {
    const std::string& name = header[c];
    if (name.empty()) {
      throw ConfigError(header_where + ": column " + std::to_string(c + 1) + " has no name");
    }
    const ColumnBinding* binding = FindColumn(name);
    if (binding == nullptr) {
      throw ConfigError(header_where + ": unknown column '" + name +
                        "' (known: " + KnownColumnList() + ")");
    }
    if (!names.insert(name).second) {
      throw ConfigError(header_where + ": column '" + name + "' appears twice");
    }
    curves.push_back(&(test->*(binding->column.curve)));
    bindings.push_back(binding);
    if (!columns_given) test->columns[name] = kNotStated;
  }
  std::vector<std::string> required = {kAxialStrainColumn, kDeviatorColumn};
  required.push_back(test->drainage == Drainage::kDrained ? kVolumetricStrainColumn
                                                          : kExcessPorePressureColumn);
  for (const std::string& name : required) {
    if (names.count(name) == 0) {
      throw ConfigError(header_where + ": " + DrainageName(test->drainage) +
                        " test needs column '" + name + "' (header: " + lines[0] + ")");
    }
  }
  for (const std::string& name : names) {
    if (test->columns.count(name) == 0) {
      throw ConfigError(header_where + ": column '" + name + "' is not described in " +
                        test->metadata_path + " (key 'columns')");
    }
  }
  for (const auto& item : test->columns) {
    if (names.count(item.first) == 0) {
      throw ConfigError(test->metadata_path + ": columns describes '" + item.first + "', which " +
                        path + " does not have");
    }
  }

  // Rows.
  for (std::size_t l = 1; l < lines.size(); ++l) {
    const std::string where = path + ":" + std::to_string(l + 1);
    if (lines[l].empty()) throw ConfigError(where + ": blank line");
    const std::vector<std::string> cells = SplitCells(lines[l]);
    if (cells.size() != header.size()) {
      throw ConfigError(where + ": " + std::to_string(cells.size()) + " cells, the header has " +
                        std::to_string(header.size()));
    }
    for (std::size_t c = 0; c < cells.size(); ++c) {
      curves[c]->push_back(ParseCell(cells[c], *bindings[c], where));
    }
    const std::vector<double>& strain = test->axial_strain_pct;
    if (strain.size() >= 2 && strain.back() < strain[strain.size() - 2]) {
      throw ConfigError(where + ": " + kAxialStrainColumn + " decreases from " +
                        FormatValue(strain[strain.size() - 2]) + " to " +
                        FormatValue(strain.back()));
    }
  }
  const std::size_t rows = test->axial_strain_pct.size();
  if (rows < 2) {
    throw ConfigError(path + ": " + std::to_string(rows) + " data rows, a curve needs at least 2");
  }
}

void CheckCurveShape(const LabTest& test) {
  TRIAXCAL_CHECK(test.axial_strain_pct.size() >= 2);
  TRIAXCAL_CHECK(test.deviator_kPa.size() == test.axial_strain_pct.size());
}

// Throws unless every grid point is finite, the grid non-decreasing and inside [lo, hi].
void ValidateGrid(const std::vector<double>& grid, double lo, double hi,
                  const std::string& context) {
  for (std::size_t i = 0; i < grid.size(); ++i) {
    const std::string name = context + " grid[" + std::to_string(i) + "] = " + FormatValue(grid[i]);
    if (!std::isfinite(grid[i])) throw ConfigError(name + ": must be finite");
    if (i > 0 && grid[i] < grid[i - 1]) {
      throw ConfigError(name + ": must be >= grid[" + std::to_string(i - 1) +
                        "] = " + FormatValue(grid[i - 1]) + " (the grid must be non-decreasing)");
    }
    if (grid[i] < lo || grid[i] > hi) {
      throw ConfigError(name + ": must be in [" + FormatValue(lo) + ", " + FormatValue(hi) +
                        "], the measured range (no extrapolation)");
    }
  }
}

// Linear interpolation at one point inside [x.front(), x.back()].
double InterpolateAt(const std::vector<double>& x, const std::vector<double>& y, double at) {
  const std::size_t j = std::lower_bound(x.begin(), x.end(), at) - x.begin();
  TRIAXCAL_CHECK(j < x.size());
  if (x[j] == at) return y[j];  // the first sample at a repeated strain
  TRIAXCAL_CHECK(j > 0);        // x[j - 1] < at < x[j]
  const double weight = (at - x[j - 1]) / (x[j] - x[j - 1]);
  return y[j - 1] + weight * (y[j] - y[j - 1]);
}

}  // namespace

const std::vector<LabCurveColumn>& LabCurveColumns() {
  static const std::vector<LabCurveColumn> columns = [] {
    std::vector<LabCurveColumn> list;
    for (const ColumnBinding& binding : kColumns) list.push_back(binding.column);
    return list;
  }();
  return columns;
}

const char* DrainageName(Drainage drainage) {
  return drainage == Drainage::kDrained ? "drained" : "undrained";
}

LabTest LoadLabTest(const std::string& metadata_path, LabMetadataKeys keys) {
  LabTest test;
  bool columns_given = false;
  ReadMetadata(metadata_path, ReadFile(metadata_path), keys, &test, &columns_given);
  ReadCurve(ReadFile(test.curve_path), columns_given, &test);
  test.warnings = LabUnitWarnings(test);
  return test;
}

LabTest ParseLabTest(const std::string& metadata_path, const std::string& metadata_text,
                     const std::string& curve_text, LabMetadataKeys keys) {
  LabTest test;
  bool columns_given = false;
  ReadMetadata(metadata_path, metadata_text, keys, &test, &columns_given);
  ReadCurve(curve_text, columns_given, &test);
  test.warnings = LabUnitWarnings(test);
  return test;
}

std::vector<std::string> LabUnitWarnings(const LabTest& test) {
  std::vector<std::string> warnings;
  const std::string file = test.metadata_path;
  if (test.confining_kPa < 2.0) {
    warnings.push_back(file + ": confining_kPa = " + FormatValue(test.confining_kPa) +
                       " is below 2 kPa: if it was written in MPa, multiply it by 1000");
  } else if (!test.deviator_kPa.empty()) {
    const double peak = *std::max_element(test.deviator_kPa.begin(), test.deviator_kPa.end());
    const double ratio = peak / test.confining_kPa;
    const std::string peak_text = test.curve_path + ": the peak deviator_kPa " + FormatValue(peak) +
                                  " is " + FormatValue(ratio) +
                                  " times confining_kPa = " + FormatValue(test.confining_kPa);
    if (ratio < 0.02) {
      warnings.push_back(peak_text +
                         " (lab peaks are 0.3-14 times it): if the column holds MPa, multiply "
                         "it by 1000");
    } else if (ratio > 100.0) {
      warnings.push_back(peak_text +
                         " (lab peaks are 0.3-14 times it): if the column holds Pa, divide it by "
                         "1000");
    }
  }
  if (!test.axial_strain_pct.empty() && test.axial_strain_pct.back() < 1.0) {
    warnings.push_back(test.curve_path + ": axial_strain_pct ends at " +
                       FormatValue(test.axial_strain_pct.back()) +
                       " % (lab tests run to 10-35 %): if the column holds fractions (0.2 for "
                       "20 %), multiply it by 100");
  }
  return warnings;
}

std::vector<LabTest> LoadLabDataSet(const std::string& index_path) {
  const std::string text = ReadFile(index_path);
  const json document = ParseJsonFile(index_path, text);
  const std::vector<std::string> index_keys = {"format", "data_set", "description", "tests",
                                               "notes"};
  const JsonObjectReader reader(index_path, text, document, index_keys, index_keys);
  reader.RequireEqual("format", kLabIndexFormat);
  const std::string data_set = reader.NonEmptyString("data_set");
  reader.NonEmptyString("description");
  reader.StringList("notes");
  const std::vector<std::string> entries = reader.StringList("tests");
  if (entries.empty()) reader.Fail("tests", "tests is empty: an index lists at least one test");

  const std::filesystem::path folder = std::filesystem::path(index_path).parent_path();
  std::vector<LabTest> tests;
  std::map<std::string, std::string> metadata_of_id;
  for (const std::string& entry : entries) {
    const std::filesystem::path entry_path(entry);
    // A data set is published: its tests carry their provenance in full.
    LabTest test = LoadLabTest(entry_path.is_absolute() ? entry : (folder / entry_path).string(),
                               LabMetadataKeys::kComplete);
    if (test.data_set != data_set) {
      throw ConfigError(test.metadata_path + ": data_set = \"" + test.data_set + "\": must be \"" +
                        data_set + "\", the data_set of " + index_path);
    }
    const auto [it, inserted] = metadata_of_id.emplace(test.test_id, test.metadata_path);
    if (!inserted) {
      throw ConfigError(index_path + ": test_id '" + test.test_id + "' appears twice (" +
                        it->second + " and " + test.metadata_path + ")");
    }
    tests.push_back(std::move(test));
  }
  return tests;
}

std::vector<double> InterpolateCurve(const std::vector<double>& x, const std::vector<double>& y,
                                     const std::vector<double>& grid) {
  TRIAXCAL_CHECK(!x.empty() && x.size() == y.size());
  TRIAXCAL_CHECK(std::is_sorted(x.begin(), x.end()));
  ValidateGrid(grid, x.front(), x.back(), "InterpolateCurve:");
  std::vector<double> values;
  values.reserve(grid.size());
  for (const double at : grid) values.push_back(InterpolateAt(x, y, at));
  return values;
}

LabTest InterpolateOnto(const LabTest& test, const std::vector<double>& axial_strain_grid_pct) {
  CheckCurveShape(test);
  const std::vector<double>& strain = test.axial_strain_pct;
  ValidateGrid(axial_strain_grid_pct, strain.front(), strain.back(),
               "InterpolateOnto(" + test.test_id + "): axial strain");
  LabTest resampled = test;
  resampled.axial_strain_pct = axial_strain_grid_pct;
  for (const ColumnBinding& binding : kColumns) {
    const LabCurveColumn& column = binding.column;
    const std::vector<double>& values = test.*column.curve;
    if (column.curve == &LabTest::axial_strain_pct || values.empty()) continue;
    TRIAXCAL_CHECK(values.size() == strain.size());
    resampled.*column.curve = InterpolateCurve(strain, values, axial_strain_grid_pct);
  }
  return resampled;
}

PeakDeviator FindPeakDeviator(const LabTest& test) {
  CheckCurveShape(test);
  const auto peak = std::max_element(test.deviator_kPa.begin(), test.deviator_kPa.end());
  PeakDeviator result;
  result.index = static_cast<std::size_t>(peak - test.deviator_kPa.begin());
  result.deviator_kPa = *peak;
  result.axial_strain_pct = test.axial_strain_pct[result.index];
  return result;
}

double SecantModulusE50MPa(const LabTest& test) {
  CheckCurveShape(test);
  const std::vector<double>& strain = test.axial_strain_pct;
  const std::vector<double>& deviator = test.deviator_kPa;
  const double peak = FindPeakDeviator(test).deviator_kPa;
  const std::string name = "E50 of " + test.test_id;
  if (!(peak > 0.0)) {
    throw ConfigError(name + ": peak deviator " + FormatValue(peak) + " kPa must be > 0");
  }
  const double half = 0.5 * peak;
  if (deviator.front() >= half) {
    throw ConfigError(name + ": first row has q = " + FormatValue(deviator.front()) +
                      " kPa, already half the peak " + FormatValue(peak) + " kPa");
  }
  // First row reaching half the peak; the previous row is below it, so q rises across the pair.
  std::size_t i = 1;
  while (deviator[i] < half) ++i;
  const double weight = (half - deviator[i - 1]) / (deviator[i] - deviator[i - 1]);
  const double strain_at_half = strain[i - 1] + weight * (strain[i] - strain[i - 1]);
  const double secant_strain = strain_at_half - strain.front();
  if (!(secant_strain > 0.0)) {
    throw ConfigError(name + ": q reaches half the peak at the first strain " +
                      FormatValue(strain.front()) + " %");
  }
  return half / secant_strain * kMpaPerKpaPerPct;
}

double InitialTangentModulusMPa(const LabTest& test, double strain_range_pct) {
  CheckCurveShape(test);
  const std::vector<double>& strain = test.axial_strain_pct;
  const std::string name = "initial tangent modulus of " + test.test_id;
  if (!(strain_range_pct > 0.0) || !std::isfinite(strain_range_pct)) {
    throw ConfigError(name + ": strain_range_pct = " + FormatValue(strain_range_pct) +
                      ": must be > 0");
  }
  const double end = strain.front() + strain_range_pct;
  if (end > strain.back()) {
    throw ConfigError(name + ": strain_range_pct = " + FormatValue(strain_range_pct) +
                      ": must be <= " + FormatValue(strain.back() - strain.front()) +
                      ", the measured strain range");
  }
  const double q_start = InterpolateAt(strain, test.deviator_kPa, strain.front());
  const double q_end = InterpolateAt(strain, test.deviator_kPa, end);
  return (q_end - q_start) / strain_range_pct * kMpaPerKpaPerPct;
}

}  // namespace triaxcal::calibrate
