// What `triaxcal run` writes: the curve and summary of each triaxial test, and with several
// confining pressures the peaks and their Mohr-Coulomb fit (the paper's Figure 7). The writers are
// the second and last place where units are converted (SI -> kPa, MPa, %; calibrate/config is
// the first).
//
// Layout of an output directory:
//   one confining pressure:   <dir>/curve.csv, <dir>/summary.json
//   several:                  <dir>/confining_<p>kPa/{curve.csv, summary.json} per pressure,
//                             <dir>/peaks.csv, <dir>/mohr_coulomb.json
// (the command adds <dir>/resolved.json, and per run <run>/fields/
// (calibrate/output/fields_output.h) and <run>/packing/ (calibrate/output/packing_output.h)). Every
// file goes to "<name>.tmp" first and is renamed once all files of the set are complete, so a
// failure leaves no half-written result.
//
// curve.csv: one row per kernel::CurvePoint, header
//   step, axial_strain_pct, deviator_kPa, axial_stress_kPa, radial_stress_kPa,
//   mean_effective_kPa, volumetric_strain_pct, excess_pore_pressure_kPa, coordination_number,
//   porosity, bonds_intact, bonds_broken_tensile, bonds_broken_shear, inertial_number,
//   unbalanced_force_ratio, bond_max_tension_N, bond_max_shear_N (the largest tension and shear
//   force on an intact bond then, 0 without bonds)
// Strains are from the start of shearing and compression positive; stresses effective.
//
// summary.json ("format": kRunSummaryFormat): the build that wrote it ("triaxcal", an object:
// calibrate/output/build_info.h), the run's status and counts, and the curve metrics of
// CurveMetrics below, each defined in the file's own "definitions" object. A metric that cannot be
// computed (a curve too short, no positive peak) is null, with the reason in "notes". "status" is
// kernel::TriaxialStatusName's (completed, stopped, unreachable_porosity, servo_did_not_converge,
// unstable); "complete" is true only for completed. A run stopped by Ctrl-C keeps its curve so far
// with status "stopped" and complete false.
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "calibrate/io/output_files.h"
#include "calibrate/lab/lab_data.h"
#include "kernel/protocol/triaxial_test.h"

namespace triaxcal::calibrate {

inline constexpr const char* kRunSummaryFormat = "triaxcal-run-summary/1";
inline constexpr const char* kMohrCoulombFormat = "triaxcal-mohr-coulomb/1";

// The residual deviator is the mean deviator of the rows in the last this much axial strain, %.
inline constexpr double kResidualStrainWindowPct = 1.0;

// Curve metrics in output units. Peak, E50 and the initial modulus are calibrate/lab_data's
// FindPeakDeviator, SecantModulusE50MPa and InitialTangentModulusMPa applied to the simulated
// curve (one definition for lab and simulation):
//   peak_deviator_kPa, axial_strain_at_peak_pct: largest q and its strain (first row reaching it);
//   E50_MPa = (q_peak / 2) / (eps_50 - eps_0), eps_50 where q first reaches q_peak / 2
//     (interpolated), eps_0 the first row's strain;
//   initial_modulus_MPa = (q(eps_0 + 0.1 %) - q(eps_0)) / 0.1 %, the chord over the first
//     kInitialTangentStrainRangePct of strain (q interpolated);
//   residual_deviator_kPa: mean q over the rows with eps >= eps_last - kResidualStrainWindowPct
//     (the whole curve if it spans less);
//   max_contraction_pct: largest volumetric strain (compression positive);
//   final_volumetric_strain_pct: last row's;
//   peak_excess_pore_pressure_kPa: largest excess pore pressure (0 when drained);
//   coordination_initial / _max / _final: first row, largest, last row (measurement sphere);
//   max_inertial_number: largest inertial number of the rows;
//   radial_stress_at_peak_kPa: effective radial stress in the peak row (the effective-stress
//     Mohr-Coulomb fit's sigma3').
struct CurveMetrics {
  std::optional<double> peak_deviator_kPa;
  std::optional<double> axial_strain_at_peak_pct;
  std::optional<double> residual_deviator_kPa;
  std::optional<double> E50_MPa;
  std::optional<double> initial_modulus_MPa;
  std::optional<double> max_contraction_pct;
  std::optional<double> final_volumetric_strain_pct;
  std::optional<double> peak_excess_pore_pressure_kPa;
  std::optional<double> coordination_initial;
  std::optional<double> coordination_max;
  std::optional<double> coordination_final;
  std::optional<double> max_inertial_number;
  std::optional<double> radial_stress_at_peak_kPa;
  // Why a metric is missing, one sentence each.
  std::vector<std::string> notes;
};

// The simulated curve as a LabTest (kPa and %; test_id = `name`), so that lab_data's metric
// helpers apply unchanged.
LabTest CurveAsLabTest(const std::vector<kernel::CurvePoint>& curve, kernel::Drainage drainage,
                       double confining_stress, const std::string& name);

// Metrics of a curve; `name` appears in the notes. Never throws for a short or odd curve: the
// metric is left empty and a note says why.
CurveMetrics ComputeCurveMetrics(const std::vector<kernel::CurvePoint>& curve,
                                 kernel::Drainage drainage, double confining_stress,
                                 const std::string& name);

// curve.csv's text (header above, "\n" line ends, numbers with 10 significant digits).
std::string CurveCsv(const std::vector<kernel::CurvePoint>& curve);

// summary.json's object for one run at `confining_stress`, Pa (keys in a reading order: status
// first, definitions and notes last).
nlohmann::ordered_json SummaryJson(const kernel::TriaxialResult& result, kernel::Drainage drainage,
                                   double confining_stress);

// Least-squares Mohr-Coulomb envelope through peak states (Figure 7 of the paper):
//   sigma1 = N sigma3 + 2 c sqrt(N),   N = (1 + sin phi) / (1 - sin phi),
// fitted as the straight line sigma1 = a + N sigma3 (least squares of sigma1 on sigma3), then
// phi = asin((N - 1) / (N + 1)) and c = a / (2 sqrt(N)). R^2 = 1 - SS_res / SS_tot of sigma1.
// With 2 points the line passes through both and R^2 = 1 by construction (the note says so);
// with fewer than 2 points, equal sigma3, or N <= 0 there is no fit (fitted false, note why).
struct MohrCoulombFit {
  std::size_t points = 0;
  bool fitted = false;
  double slope_N = 0.0;        // N (-)
  double intercept_kPa = 0.0;  // a = 2 c sqrt(N), kPa
  double cohesion_kPa = 0.0;
  double friction_angle_deg = 0.0;
  double r_squared = 0.0;
  std::string note;
};
MohrCoulombFit FitMohrCoulomb(const std::vector<double>& sigma3_kPa,
                              const std::vector<double>& sigma1_kPa);

// One run of a series, for peaks.csv and mohr_coulomb.json.
struct PeakRow {
  double confining_kPa = 0.0;
  std::string status;  // TriaxialStatusName
  CurveMetrics metrics;
};
PeakRow MakePeakRow(const kernel::TriaxialResult& result, kernel::Drainage drainage,
                    double confining_stress);

// peaks.csv: confining_kPa, status, peak_deviator_kPa, axial_strain_at_peak_pct,
// sigma1_at_peak_kPa (= confining + q_peak), radial_stress_at_peak_kPa, E50_MPa,
// residual_deviator_kPa, peak_excess_pore_pressure_kPa; an empty cell where a metric is missing.
std::string PeaksCsv(const std::vector<PeakRow>& rows);

// mohr_coulomb.json: the fit over the completed runs' peaks with sigma3 = the confining pressure
// and sigma1 = sigma3 + q_peak (the paper's axes; for undrained tests the total-stress envelope),
// and under "effective_stress" the same fit with sigma3' = the effective radial stress at the
// peak. "complete" is false when fewer runs completed than `planned_runs`.
nlohmann::ordered_json MohrCoulombJson(const std::vector<PeakRow>& rows, std::size_t planned_runs);

// Name of a run's subfolder: "confining_100kPa", "confining_12.5kPa".
std::string ConfiningFolderName(double confining_stress);

// Creates `dir` if needed and writes curve.csv and summary.json of one run into it, atomically.
void WriteRunFiles(const std::string& dir, const kernel::TriaxialResult& result,
                   kernel::Drainage drainage, double confining_stress);

// Writes peaks.csv and mohr_coulomb.json of a series into `dir`, atomically.
void WriteSeriesFiles(const std::string& dir, const std::vector<PeakRow>& rows,
                      std::size_t planned_runs);

}  // namespace triaxcal::calibrate
