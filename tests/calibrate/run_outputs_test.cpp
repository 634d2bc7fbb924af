// Tests of calibrate/run_outputs: a hand-made curve (a test fixture, not a simulation) gives the
// expected CSV and summary metrics, the Mohr-Coulomb fit recovers c and phi from exact points,
// and a write that fails midway leaves nothing behind.
#include "calibrate/output/run_outputs.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "calibrate/output/build_info.h"
#include "tests/calibrate/test_support.h"

namespace triaxcal::calibrate {
namespace {

namespace fs = std::filesystem;
using testing::ReadText;
using testing::TempDir;

constexpr double kPi = 3.14159265358979323846;
// The fixture's values go through one or two unit conversions (x100, /1000) and one
// interpolation; 1e-12 relative covers their rounding.
constexpr double kExactTolerance = 1e-12;

// A drained curve at 100 kPa with known metrics (strain %, q kPa):
//   (0, 0) (0.1, 20) (0.2, 40) (0.4, 60) (1, 100) (2, 120) (3, 110) (4, 100) (5, 90)
// peak 120 kPa at 2 %; E50 = 60 kPa / 0.4 % = 15 MPa (q = 60 exactly at a row); initial modulus
// over 0.1 % = 20 kPa / 0.1 % = 20 MPa; residual over the last 1 % = mean(100, 90) = 95 kPa;
// volumetric strain peaks at 0.2 % (1 %) and ends at -0.2 %; coordination 5.0 .. 5.3 .. 4.4.
kernel::TriaxialResult FixtureResult(kernel::Drainage drainage = kernel::Drainage::kDrained) {
  const double strain[] = {0, 0.001, 0.002, 0.004, 0.01, 0.02, 0.03, 0.04, 0.05};
  const double q_kpa[] = {0, 20, 40, 60, 100, 120, 110, 100, 90};
  const double volumetric[] = {0, 0.0005, 0.001, 0.0015, 0.002, 0.001, 0, -0.001, -0.002};
  const double coordination[] = {5.0, 5.1, 5.2, 5.3, 5.0, 4.8, 4.6, 4.5, 4.4};
  const double inertial[] = {1e-3, 1.1e-3, 1.2e-3, 1.1e-3, 1e-3, 0.9e-3, 0.9e-3, 0.9e-3, 0.9e-3};
  kernel::TriaxialResult result;
  result.status = kernel::TriaxialStatus::kCompleted;
  result.message = "completed";
  result.particles = 1000;
  result.porosity_generated = 0.40;
  result.porosity_consolidated = 0.39;
  result.generation_friction = 0.3;
  result.consolidation_steps = 1234;
  result.shear_steps = 800;
  result.time_step = 2e-6;
  result.stability_limit = 5e-6;
  result.stability_checks = 7;
  result.time_step_limit = 4.5e-6;
  result.time_step_over_limit = 2e-6 / 4.5e-6;
  result.axial_strain_rate = 2.5;
  result.confining_stress_consolidated = 100e3;
  result.wall_time_s = 2.0;
  result.particle_steps_per_s = 1000.0 * (1234 + 800) / 2.0;
  for (int i = 0; i < 9; ++i) {
    kernel::CurvePoint c;
    c.step = 100 * i;
    c.axial_strain = strain[i];
    c.radial_stress = 100e3;
    c.deviator = 1e3 * q_kpa[i];
    c.axial_stress = c.radial_stress + c.deviator;
    c.mean_effective = (c.axial_stress + 2.0 * c.radial_stress) / 3.0;
    c.volumetric_strain = drainage == kernel::Drainage::kDrained ? volumetric[i] : 0.0;
    // Undrained: u rises to 30 kPa at 1 % and falls to -10 kPa.
    const double u_kpa[] = {0, 5, 10, 20, 30, 20, 10, 0, -10};
    c.excess_pore_pressure = drainage == kernel::Drainage::kUndrained ? 1e3 * u_kpa[i] : 0.0;
    c.coordination_number = coordination[i];
    c.porosity = 0.39;
    c.bonds_intact = 10 - i;
    c.bonds_broken_tensile = i;
    c.bonds_broken_shear = 0;
    c.inertial_number = inertial[i];
    c.force_ratio = 0.01;
    result.curve.push_back(c);
  }
  return result;
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

}  // namespace

TEST_CASE("curve.csv has the documented header and one row per curve point",
          "[calibrate][run_outputs]") {
  const std::vector<std::string> lines = Lines(CurveCsv(FixtureResult().curve));
  REQUIRE(lines.size() == 10);
  CHECK(lines[0] ==
        "step,axial_strain_pct,deviator_kPa,axial_stress_kPa,radial_stress_kPa,"
        "mean_effective_kPa,volumetric_strain_pct,excess_pore_pressure_kPa,coordination_number,"
        "porosity,bonds_intact,bonds_broken_tensile,bonds_broken_shear,inertial_number,"
        "unbalanced_force_ratio,bond_max_tension_N,bond_max_shear_N");
  CHECK(lines[1] == "0,0,0,100,100,100,0,0,5,0.39,10,0,0,0.001,0.01,0,0");
  // 2 % strain, q = 120 kPa, p' = (220 + 2 x 100) / 3 = 140 kPa, eps_v = 0.1 %.
  CHECK(lines[6] == "500,2,120,220,100,140,0.1,0,4.8,0.39,5,5,0,0.0009,0.01,0,0");
}

TEST_CASE("curve metrics of the fixture have their hand-computed values",
          "[calibrate][run_outputs]") {
  const kernel::TriaxialResult fixture = FixtureResult();
  const CurveMetrics m =
      ComputeCurveMetrics(fixture.curve, kernel::Drainage::kDrained, 100e3, "fixture");
  CHECK(m.notes.empty());
  CHECK(*m.peak_deviator_kPa == Approx(120.0).epsilon(kExactTolerance));
  CHECK(*m.axial_strain_at_peak_pct == Approx(2.0).epsilon(kExactTolerance));
  CHECK(*m.E50_MPa == Approx(15.0).epsilon(kExactTolerance));
  CHECK(*m.initial_modulus_MPa == Approx(20.0).epsilon(kExactTolerance));
  CHECK(*m.residual_deviator_kPa == Approx(95.0).epsilon(kExactTolerance));
  CHECK(*m.max_contraction_pct == Approx(0.2).epsilon(kExactTolerance));
  CHECK(*m.final_volumetric_strain_pct == Approx(-0.2).epsilon(kExactTolerance));
  CHECK(*m.peak_excess_pore_pressure_kPa == 0.0);
  CHECK(*m.coordination_initial == 5.0);
  CHECK(*m.coordination_max == 5.3);
  CHECK(*m.coordination_final == 4.4);
  CHECK(*m.max_inertial_number == 1.2e-3);
  CHECK(*m.radial_stress_at_peak_kPa == Approx(100.0).epsilon(kExactTolerance));

  const CurveMetrics undrained =
      ComputeCurveMetrics(FixtureResult(kernel::Drainage::kUndrained).curve,
                          kernel::Drainage::kUndrained, 100e3, "fixture");
  CHECK(*undrained.peak_excess_pore_pressure_kPa == Approx(30.0).epsilon(kExactTolerance));
}

TEST_CASE("metrics of short or empty curves are missing, with a note", "[calibrate][run_outputs]") {
  const CurveMetrics none = ComputeCurveMetrics({}, kernel::Drainage::kDrained, 100e3, "empty");
  CHECK_FALSE(none.peak_deviator_kPa.has_value());
  CHECK_FALSE(none.coordination_initial.has_value());
  REQUIRE(none.notes.size() == 1);
  CHECK_THAT(none.notes[0], Catch::Contains("no rows"));

  std::vector<kernel::CurvePoint> one(1);
  one[0].coordination_number = 4.0;
  const CurveMetrics single = ComputeCurveMetrics(one, kernel::Drainage::kDrained, 100e3, "one");
  CHECK_FALSE(single.peak_deviator_kPa.has_value());
  CHECK(*single.coordination_initial == 4.0);

  // A curve that never rises: no E50 (lab_data's ConfigError becomes a note), the rest present.
  std::vector<kernel::CurvePoint> flat(3);
  for (int i = 0; i < 3; ++i) flat[i].axial_strain = 0.01 * i;
  const CurveMetrics f = ComputeCurveMetrics(flat, kernel::Drainage::kDrained, 100e3, "flat");
  CHECK(*f.peak_deviator_kPa == 0.0);
  CHECK_FALSE(f.E50_MPa.has_value());
  CHECK_THAT(f.notes.at(0), Catch::StartsWith("E50_MPa: E50 of flat: peak deviator 0 kPa"));
}

TEST_CASE("summary.json has every documented key and the fixture's values",
          "[calibrate][run_outputs]") {
  const nlohmann::ordered_json s = SummaryJson(FixtureResult(), kernel::Drainage::kDrained, 100e3);
  for (const char* key : {kBuildInfoKey,
                          "status",
                          "particles",
                          "porosity_generated",
                          "porosity_consolidated",
                          "consolidation_steps",
                          "shear_steps",
                          "peak_deviator_kPa",
                          "axial_strain_at_peak_pct",
                          "residual_deviator_kPa",
                          "E50_MPa",
                          "initial_modulus_MPa",
                          "max_contraction_pct",
                          "final_volumetric_strain_pct",
                          "peak_excess_pore_pressure_kPa",
                          "coordination_initial",
                          "coordination_max",
                          "coordination_final",
                          "max_inertial_number",
                          "time_step_s",
                          "stability_limit_s",
                          "time_step_over_stability_limit",
                          "time_step_limit_s",
                          "time_step_over_limit",
                          "stability_checks",
                          "wall_time_s",
                          "particle_steps_per_s",
                          "definitions",
                          "notes"}) {
    INFO(key);
    CHECK(s.contains(key));
  }
  CHECK(s["format"] == kRunSummaryFormat);
  CHECK(s[kBuildInfoKey] == BuildInfoJson());
  CHECK(s["definitions"].contains(kBuildInfoKey));
  CHECK(s["status"] == "completed");
  CHECK(s["complete"] == true);
  CHECK(s["drainage"] == "drained");
  CHECK(s["confining_kPa"].get<double>() == 100.0);
  CHECK(s["particles"] == 1000);
  CHECK(s["consolidation_steps"] == 1234);
  CHECK(s["shear_steps"] == 800);
  CHECK(s["peak_deviator_kPa"].get<double>() == Approx(120.0).epsilon(kExactTolerance));
  CHECK(s["E50_MPa"].get<double>() == Approx(15.0).epsilon(kExactTolerance));
  CHECK(s["residual_deviator_kPa"].get<double>() == Approx(95.0).epsilon(kExactTolerance));
  CHECK(s["particle_steps_per_s"].get<double>() == 1017000.0);
  CHECK(s["stability_limit_s"].get<double>() == 5e-6);
  CHECK(s["time_step_over_stability_limit"].get<double>() == Approx(0.4).epsilon(kExactTolerance));
  CHECK(s["definitions"].contains("stability_limit_s"));
  CHECK(s["time_step_limit_s"].get<double>() == 4.5e-6);
  CHECK(s["time_step_over_limit"].get<double>() == Approx(2.0 / 4.5).epsilon(kExactTolerance));
  CHECK(s["stability_checks"] == 7);
  CHECK_THAT(s["definitions"]["time_step_limit_s"].get<std::string>(),
             Catch::Contains("0.9 x stability_limit_s"));
  CHECK_THAT(s["definitions"]["residual_deviator_kPa"].get<std::string>(),
             Catch::Contains("last 1 % of axial strain"));
  CHECK_THAT(s["definitions"]["initial_modulus_MPa"].get<std::string>(),
             Catch::Contains("first 0.1 % of axial strain"));

  kernel::TriaxialResult stopped = FixtureResult();
  stopped.status = kernel::TriaxialStatus::kStopped;
  const nlohmann::ordered_json t = SummaryJson(stopped, kernel::Drainage::kDrained, 100e3);
  CHECK(t["status"] == "stopped");
  CHECK(t["complete"] == false);

  // Before consolidation ends the kernel leaves 0 in the stage's fields: null, not 0.
  kernel::TriaxialResult failed;
  failed.status = kernel::TriaxialStatus::kServoDidNotConverge;
  const nlohmann::ordered_json u = SummaryJson(failed, kernel::Drainage::kDrained, 100e3);
  CHECK(u["porosity_consolidated"].is_null());
  CHECK(u["peak_deviator_kPa"].is_null());
  CHECK(u["status"] == "servo_did_not_converge");
}

TEST_CASE("the Mohr-Coulomb fit recovers c and phi from exact points", "[calibrate][run_outputs]") {
  // c = 20 kPa, phi = 30 deg: N = (1 + 1/2) / (1 - 1/2) = 3, 2 c sqrt(N) = 40 sqrt(3).
  const double c = 20.0, n = 3.0;
  std::vector<double> s3 = {100, 200, 300}, s1;
  for (const double x : s3) s1.push_back(n * x + 2.0 * c * std::sqrt(n));
  const MohrCoulombFit fit = FitMohrCoulomb(s3, s1);
  REQUIRE(fit.fitted);
  CHECK(fit.points == 3);
  // A least-squares solve of exact data: residual round-off only.
  CHECK(fit.cohesion_kPa == Approx(20.0).epsilon(1e-10));
  CHECK(fit.friction_angle_deg == Approx(30.0).epsilon(1e-10));
  CHECK(fit.slope_N == Approx(3.0).epsilon(1e-12));
  CHECK(fit.r_squared == Approx(1.0).epsilon(1e-12));

  const MohrCoulombFit two = FitMohrCoulomb({100, 300}, {s1[0], s1[2]});
  REQUIRE(two.fitted);
  CHECK(two.friction_angle_deg == Approx(30.0).epsilon(1e-10));
  CHECK(two.r_squared == 1.0);
  CHECK_THAT(two.note, Catch::Contains("R^2 = 1 by construction"));

  const MohrCoulombFit one = FitMohrCoulomb({100}, {s1[0]});
  CHECK_FALSE(one.fitted);
  CHECK_THAT(one.note, Catch::Contains("fewer than 2"));

  // Scattered points, by hand: N = 50000 / 20000 = 2.5, a = 1600/3 - 500 = 100/3,
  // SS_res = 5000/3, SS_tot = 380000/3, R^2 = 1 - 1/76.
  const MohrCoulombFit scattered = FitMohrCoulomb({100, 200, 300}, {300, 500, 800});
  REQUIRE(scattered.fitted);
  CHECK(scattered.slope_N == Approx(2.5).epsilon(1e-12));
  CHECK(scattered.r_squared == Approx(1.0 - 1.0 / 76.0).epsilon(1e-12));
  CHECK(scattered.friction_angle_deg == Approx(std::asin(1.5 / 3.5) * 180.0 / kPi).epsilon(1e-12));
  CHECK(scattered.cohesion_kPa == Approx(100.0 / 3.0 / (2.0 * std::sqrt(2.5))).epsilon(1e-12));

  CHECK_FALSE(FitMohrCoulomb({100, 100}, {200, 300}).fitted);  // one sigma3
  CHECK_FALSE(FitMohrCoulomb({100, 200}, {300, 250}).fitted);  // N < 0
}

TEST_CASE("peaks.csv and mohr_coulomb.json use the completed runs only",
          "[calibrate][run_outputs]") {
  std::vector<PeakRow> rows;
  for (const double kpa : {100.0, 200.0, 300.0}) {
    kernel::TriaxialResult r = FixtureResult();
    // Scale q so that sigma1 = 3 sigma3 + 40 sqrt(3) (c = 20 kPa, phi = 30 deg) at the peak.
    const double scale = (2.0 * kpa + 40.0 * std::sqrt(3.0)) / 120.0;
    for (kernel::CurvePoint& c : r.curve) {
      c.deviator *= scale;
      c.radial_stress = 1e3 * kpa;
    }
    rows.push_back(MakePeakRow(r, kernel::Drainage::kDrained, 1e3 * kpa));
  }
  const nlohmann::ordered_json all = MohrCoulombJson(rows, 3);
  CHECK(all["complete"] == true);
  CHECK(all["cohesion_kPa"].get<double>() == Approx(20.0).epsilon(1e-10));
  CHECK(all["friction_angle_deg"].get<double>() == Approx(30.0).epsilon(1e-10));
  CHECK(all["effective_stress"]["friction_angle_deg"].get<double>() == Approx(30.0).epsilon(1e-10));

  const std::vector<std::string> lines = Lines(PeaksCsv(rows));
  REQUIRE(lines.size() == 4);
  CHECK(lines[0] ==
        "confining_kPa,status,peak_deviator_kPa,axial_strain_at_peak_pct,sigma1_at_peak_kPa,"
        "radial_stress_at_peak_kPa,E50_MPa,residual_deviator_kPa,peak_excess_pore_pressure_kPa");
  CHECK_THAT(lines[1], Catch::StartsWith("100,completed,"));

  rows[2].status = "stopped";
  const nlohmann::ordered_json partial = MohrCoulombJson(rows, 3);
  CHECK(partial["complete"] == false);
  CHECK(partial["completed_runs"] == 2);
  CHECK(partial["r_squared"].get<double>() == 1.0);
  const nlohmann::ordered_json lone = MohrCoulombJson({rows[0]}, 3);
  CHECK(lone["fitted"] == false);
  CHECK(lone["cohesion_kPa"].is_null());
}

TEST_CASE("run folders are named after the confining pressure", "[calibrate][run_outputs]") {
  CHECK(ConfiningFolderName(100e3) == "confining_100kPa");
  CHECK(ConfiningFolderName(12.5e3) == "confining_12.5kPa");
}

TEST_CASE("WriteRunFiles writes curve.csv and summary.json and no temporary file",
          "[calibrate][run_outputs]") {
  TempDir dir("write");
  const fs::path run = dir.path() / "confining_100kPa";
  WriteRunFiles(run.string(), FixtureResult(), kernel::Drainage::kDrained, 100e3);
  CHECK(ReadText(run / "curve.csv") == CurveCsv(FixtureResult().curve));
  const auto summary = nlohmann::json::parse(ReadText(run / "summary.json"));
  CHECK(summary["E50_MPa"].get<double>() == Approx(15.0).epsilon(kExactTolerance));
  std::vector<std::string> entries = dir.Entries();
  std::sort(entries.begin(), entries.end());
  CHECK(entries == std::vector<std::string>{"confining_100kPa", "confining_100kPa/curve.csv",
                                            "confining_100kPa/summary.json"});
}

TEST_CASE("a write that fails midway leaves no file behind and keeps older files",
          "[calibrate][run_outputs]") {
  TempDir dir("fail");
  const fs::path kept = dir.path() / "a.csv";
  std::ofstream(kept) << "old";
  // The second file's folder does not exist: its .tmp cannot be created after the first's was.
  CHECK_THROWS_AS(WriteFilesAtomically({{kept.string(), "new"},
                                        {(dir.path() / "missing" / "b.json").string(), "{}"}}),
                  std::runtime_error);
  CHECK(dir.Entries() == std::vector<std::string>{"a.csv"});
  CHECK(ReadText(kept) == "old");

  // An unwritable run folder (its parent is a file; root ignores permission bits, so a chmod
  // would not do): nothing is written.
  const fs::path blocker = dir.path() / "blocker";
  std::ofstream(blocker) << "x";
  CHECK_THROWS_WITH(
      WriteRunFiles((blocker / "run").string(), FixtureResult(), kernel::Drainage::kDrained, 1e5),
      Catch::StartsWith("cannot create "));
  std::vector<std::string> entries = dir.Entries();
  std::sort(entries.begin(), entries.end());
  CHECK(entries == std::vector<std::string>{"a.csv", "blocker"});
}

TEST_CASE("outputs are never written through a symbolic link", "[calibrate][run_outputs]") {
  TempDir dir("links");
  const fs::path outside = dir.path() / "outside.txt";
  std::ofstream(outside) << "precious";
  const fs::path out = dir.path() / "out";
  fs::create_directory(out);
  // A link where the temporary goes, and one in place of the file itself (a resumed folder
  // whose calibration.json.tmp or table.csv was made a link to a file elsewhere).
  fs::create_symlink(outside, out / "calibration.json.tmp");
  fs::create_symlink(outside, out / "table.csv");
  WriteFilesAtomically(
      {{(out / "calibration.json").string(), "{}\n"}, {(out / "table.csv").string(), "a,b\n"}});
  // Before: the temporary was opened through the link, overwriting outside.txt.
  CHECK(ReadText(outside) == "precious");
  CHECK(ReadText(out / "calibration.json") == "{}\n");
  CHECK_FALSE(fs::is_symlink(out / "table.csv"));
  CHECK(ReadText(out / "table.csv") == "a,b\n");
  CHECK_FALSE(fs::exists(fs::symlink_status(out / "calibration.json.tmp")));
}

TEST_CASE("WriteNewFileAtomically creates a file only where nothing is",
          "[calibrate][run_outputs]") {
  TempDir dir("claim");
  const fs::path path = dir.path() / "resolved.json";
  CHECK(WriteNewFileAtomically({path.string(), "first\n"}));
  CHECK_FALSE(WriteNewFileAtomically({path.string(), "second\n"}));
  CHECK(ReadText(path) == "first\n");
  const fs::path link = dir.path() / "link.json";
  fs::create_symlink(dir.path() / "nowhere", link);  // a dangling link counts as something
  CHECK_FALSE(WriteNewFileAtomically({link.string(), "x"}));
  CHECK_FALSE(fs::exists(dir.path() / "nowhere"));
  std::vector<std::string> entries = dir.Entries();
  std::sort(entries.begin(), entries.end());
  CHECK(entries == std::vector<std::string>{"link.json", "resolved.json"});  // no temporary
}

TEST_CASE("a folder to be resumed with a symbolic link inside is refused naming the link",
          "[calibrate][run_outputs]") {
  TempDir dir("links_inside");
  const fs::path out = dir.path() / "out";
  fs::create_directories(out / "fit" / "a");
  std::ofstream(out / "fit" / "a" / "curve.csv") << "x";
  CHECK_NOTHROW(RefuseSymbolicLinksInside("calibrate", out.string()));
  fs::create_directory(dir.path() / "elsewhere");
  fs::create_symlink(dir.path() / "elsewhere", out / "fit" / "b");
  CHECK_THROWS_WITH(RefuseSymbolicLinksInside("calibrate", out.string()),
                    "calibrate --out " + out.string() + ": " + (out / "fit" / "b").string() +
                        " is a symbolic link; outputs are never written through one (remove it, "
                        "or choose a new --out)");
  // --out itself may be a link.
  fs::remove(out / "fit" / "b");
  fs::create_symlink(out, dir.path() / "out_link");
  CHECK_NOTHROW(RefuseSymbolicLinksInside("calibrate", (dir.path() / "out_link").string()));
}

}  // namespace triaxcal::calibrate
