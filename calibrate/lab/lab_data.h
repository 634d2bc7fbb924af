// Laboratory triaxial tests: the curves a calibration fits, loaded from data/lab/ and checked.
//
// A test is a metadata file (<test_id>.json) plus the curve it names (<test_id>.csv); a data set
// is an index.json listing its tests. The format, its units and its validation rules are
// specified in data/lab/README.md; this header repeats the rules the code enforces.
//
// Units: LabTest keeps the units of the files, which carry them in their names (kPa, %, g/cm^3),
// like every config key. Nothing here converts to SI; a protocol that needs Pa gets it through
// calibrate/config.
#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace triaxcal::calibrate {

// Value of the metadata key "format" this loader reads; another value is rejected.
inline constexpr const char* kLabTestFormat = "triaxcal-lab-test/1";
inline constexpr const char* kLabIndexFormat = "triaxcal-lab-index/1";

enum class Drainage { kDrained, kUndrained };

// Which metadata keys a test must give (data/lab/README.md, "Metadata file").
enum class LabMetadataKeys {
  // Only what a calibration reads: format, test_id, drainage, curve_file, confining_kPa. Every
  // other key may be left out and then takes its default below. For a user's own (private)
  // tests, whose provenance and licence may be unknown or not theirs to state.
  kCalibrationMinimum,
  // Every key: the tests of a published data set (an index.json, such as data/lab/fundao) carry
  // their provenance, licence and conversion in full.
  kComplete,
};

// Defaults of the keys a test may leave out (kCalibrationMinimum). "notes" and "conversion"
// default to empty lists; the nullable numbers and specimen_preparation to null; test_type to
// "triaxial_compression"; mean_effective_initial_kPa to confining_kPa (isotropic consolidation);
// "columns" to each CSV column described as kNotStated.
// data_set:
inline constexpr const char* kPrivateDataSet = "private";
// material, density_note, specific_gravity_note:
inline constexpr const char* kNotStated = "not stated";
// source, source_file, source_sha256, licence, attribution:
inline constexpr const char* kPrivateNotStated = "private, not stated";

// "drained" or "undrained", as in the metadata.
const char* DrainageName(Drainage drainage);

// One triaxial compression test: metadata and the curve, one vector entry per CSV row.
struct LabTest {
  // --- Metadata (<test_id>.json). Nullable keys may be null; which keys are required depends
  // on LabMetadataKeys (a key left out holds its default). ---
  std::string test_id;    // "TX-01", "TMD1"
  std::string data_set;   // "fundao", "kfs": must match the index it is listed in
  std::string material;   // free text: soil, origin, index properties
  std::string test_type;  // "triaxial_compression" (the only value accepted so far)
  Drainage drainage = Drainage::kDrained;
  // Effective radial (cell minus back) stress at the start of shearing, kPa; > 0.
  double confining_kPa = 0.0;
  // Mean effective stress p' at the start of shearing, kPa; > 0.
  double mean_effective_initial_kPa = 0.0;
  // Initial state. Each may be null; density_note says where the values come from or why
  // they are missing (required, non-empty).
  std::optional<double> void_ratio_initial;    // e0, > 0
  std::optional<double> dry_density_g_cm3;     // > 0
  std::optional<double> relative_density_pct;  // Dr0, %
  std::string density_note;
  // Gs, > 0, or null; specific_gravity_note gives its source or why it is unknown.
  std::optional<double> specific_gravity;
  std::string specific_gravity_note;
  std::optional<std::string> specimen_preparation;  // "air pluviation", ...
  std::string source;         // where the raw data came from (repository, commit, path)
  std::string source_file;    // raw file, relative to the data set's raw-data folder
  std::string source_sha256;  // of source_file
  std::string licence;
  std::string attribution;
  std::vector<std::string> notes;       // provenance notes and open questions
  std::vector<std::string> conversion;  // every change made to the raw data, in order
  // CSV column name -> where its values come from. Its keys equal the CSV header's columns.
  std::map<std::string, std::string> columns;

  // Paths the test was read from (the curve path is resolved beside the metadata file).
  std::string metadata_path;
  std::string curve_path;

  // --- Curve (<test_id>.csv). An absent optional column leaves its vector empty. ---
  std::vector<double> axial_strain_pct;          // required; non-decreasing
  std::vector<double> deviator_kPa;              // required; q = sigma1' - sigma3'
  std::vector<double> volumetric_strain_pct;     // required if drained; compression positive
  std::vector<double> excess_pore_pressure_kPa;  // required if undrained; 0 at the start
  std::vector<double> mean_effective_kPa;        // optional; p'
  std::vector<double> void_ratio;                // optional; e

  // Magnitudes that suggest another unit than the column's name (LabUnitWarnings), each naming
  // the file and what to check. The test is still used; a calibration reports them as notes.
  std::vector<std::string> warnings;
};

// A curve column of the format (data/lab/README.md, "Curve file") and the LabTest vector it fills.
struct LabCurveColumn {
  const char* name;  // "axial_strain_pct", ...
  std::vector<double> LabTest::*curve;
};

// Every curve column, in the order of data/lab/README.md: axial_strain_pct, deviator_kPa,
// volumetric_strain_pct, excess_pore_pressure_kPa, mean_effective_kPa, void_ratio.
const std::vector<LabCurveColumn>& LabCurveColumns();

// Reads <test>.json and the CSV it names, and validates both (data/lab/README.md):
//  - JSON: valid syntax, no duplicate keys, the keys `keys` requires present, every key given
//    of its documented type, no unknown key, format == kLabTestFormat, drainage "drained" or
//    "undrained", test_type "triaxial_compression", positive stresses, densities and Gs where
//    given;
//  - CSV: header of known column names (the unit is in the name), each at most once, equal to
//    the metadata's "columns"; axial_strain_pct and deviator_kPa always; volumetric_strain_pct
//    for a drained test; excess_pore_pressure_kPa for an undrained one; every row as many cells
//    as the header, no empty cell, each a complete finite number; at least 2 rows; axial strain
//    non-decreasing (equal neighbours allowed: loggers record stress relaxing at one strain);
//  - ranges: confining_kPa and mean_effective_initial_kPa in [1e-3, 1e6] (those a job takes,
//    calibrate/job/config.h), void_ratio_initial in (0, 10], dry_density_g_cm3 and
//    specific_gravity in (0, 25], relative_density_pct in [-50, 150]; strains in the curve in
//    [-100, 100] %, stresses in [-1e7, 1e7] kPa, void ratios in [0, 10].
// Magnitudes that suggest another unit are not errors but LabTest::warnings (LabUnitWarnings).
// LF or CRLF line endings and a UTF-8 byte-order mark are accepted; a blank line is not.
// Throws ConfigError naming the file, the line where known, and the reason, e.g.
//   "data/lab/kfs/TMD1.csv:17: axial_strain_pct decreases from 3.2 to 3.1".
LabTest LoadLabTest(const std::string& metadata_path,
                    LabMetadataKeys keys = LabMetadataKeys::kCalibrationMinimum);

// LoadLabTest on texts in memory: `metadata_text` read as if from `metadata_path`, `curve_text`
// as the curve it names (its curve_path resolved the same way, used in messages). For a writer
// to check what it would write by the loader's own rules before writing a byte.
LabTest ParseLabTest(const std::string& metadata_path, const std::string& metadata_text,
                     const std::string& curve_text,
                     LabMetadataKeys keys = LabMetadataKeys::kCalibrationMinimum);

// Warnings for a test whose magnitudes suggest a unit other than its columns' (a lab file
// converted by hand is where that happens): a confining stress below 2 kPa (MPa?); a peak
// deviator below 0.02 times the confining stress (MPa in a kPa column: real peaks are 0.3-14
// times it in data/lab/) or above 100 times it (Pa); a curve that ends below 1 % axial strain
// (strain as a fraction: real tests run to 10-35 %). LoadLabTest stores them in test.warnings.
std::vector<std::string> LabUnitWarnings(const LabTest& test);

// Reads index.json ({"format", "data_set", "description", "tests": [metadata files relative to
// the index], "notes"}) and loads every test it lists, in order, each with every metadata key
// required (LabMetadataKeys::kComplete). Throws ConfigError for a bad
// index, a bad test, a test whose data_set differs from the index's, or a repeated test_id.
std::vector<LabTest> LoadLabDataSet(const std::string& index_path);

// Linear interpolation of the curve y(x) at each grid point. x must be non-decreasing with
// x.size() == y.size() >= 1 (checked: programmer error); grid points must be finite,
// non-decreasing and inside [x.front(), x.back()] (ConfigError otherwise: no extrapolation).
// Where x repeats a value, a grid point equal to it takes y of the first such sample.
std::vector<double> InterpolateCurve(const std::vector<double>& x, const std::vector<double>& y,
                                     const std::vector<double>& grid);

// The test with every curve it has resampled at axial_strain_grid_pct (% axial strain) by
// InterpolateCurve; metadata copied. ConfigError (naming the test) for a grid point outside the
// measured strain range.
LabTest InterpolateOnto(const LabTest& test, const std::vector<double>& axial_strain_grid_pct);

struct PeakDeviator {
  double deviator_kPa = 0.0;
  double axial_strain_pct = 0.0;
  std::size_t index = 0;  // row of the peak in the curve
};

// Largest deviator of the recorded curve and where it occurs (the first row reaching it). For an
// undrained test that liquefies this is the instability peak; for a dilative undrained test it
// is often the last row.
PeakDeviator FindPeakDeviator(const LabTest& test);

// Strain range over which InitialTangentModulusMPa takes its chord by default, % axial strain.
// Over 0.1 % each shipped KFS curve has 2-8 samples; over 0.05 % some have only one or two, and
// logger noise dominates (TMU-MT4: 5 MPa over 0.05 %, 11 MPa over 0.1 %). The KFS curves already
// bend within 0.1 %: the chord over 0.05 % is up to ~30 % stiffer, so E_i depends on this range
// and must be reported with it. On Fundao's coarser grid (first step 0.1-1 %) any range below
// the first step gives the secant of the first segment.
inline constexpr double kInitialTangentStrainRangePct = 0.1;

// E50, the secant Young's modulus at half the peak deviator, MPa:
//   E50 = (q_peak / 2) / (eps_50 - eps_0)
// where q_peak is FindPeakDeviator's deviator, eps_0 the axial strain of the first row (start of
// shearing) and eps_50 the axial strain where q first reaches q_peak / 2, interpolated linearly
// between rows. The secant runs from (eps_0, 0), so a small seating deviator in the first row
// does not shift it. ConfigError (naming the test) if q_peak <= 0 or the first row already has
// q >= q_peak / 2. Same definition for drained and undrained tests (the latter gives Eu50).
double SecantModulusE50MPa(const LabTest& test);

// Initial tangent modulus, MPa, as the chord over the first strain_range_pct of the curve:
//   E_i = (q(eps_0 + d) - q(eps_0)) / d,   d = strain_range_pct (% axial strain),
// with q interpolated linearly at eps_0 + d. ConfigError if d <= 0 or eps_0 + d lies beyond the
// last row.
double InitialTangentModulusMPa(const LabTest& test,
                                double strain_range_pct = kInitialTangentStrainRangePct);

}  // namespace triaxcal::calibrate
