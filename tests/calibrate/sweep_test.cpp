// Tests of calibrate/sweep and `triaxcal sweep`: bad sweep files are rejected with messages that
// name the key, the value and the rule; each point is the base job with its keys set; a tiny OAT
// sweep writes its table and sensitivities, a point sheared on a shared packing equals a lone run
// of that point, and a sweep resumed from a cut journal, or after SIGKILL, writes the same table.
#include "calibrate/study/sweep.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "calibrate/io/journal.h"
#include "calibrate/output/build_info.h"
#include "calibrate/output/run_outputs.h"
#include "kernel/core/error.h"
#include "tests/calibrate/test_support.h"

namespace triaxcal::calibrate {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::ReadText;
using testing::StartTriaxcal;
using testing::RunTriaxcalToLog;
using testing::TempDir;

const std::string kSourceDir = TRIAXCAL_SOURCE_DIR;

// A tiny sample (10 x 20 mm, ~140 spheres) with a fixed generation friction, to 1 % strain: about
// 0.1 s per point.
const char* const kTinyBase = R"({
  "sample": {"diameter_mm": 10, "height_mm": 20, "porosity": 0.45, "generation_friction": 0.3},
  "test": {"confining_kPa": 100, "axial_strain_end_pct": 1, "measurement_radius_mm": 4},
  "engine": {"threads": 1}})";

json TinySweep(const std::string& design, const std::string& parameters) {
  return json::parse(std::string("{\"base\": ") + kTinyBase + ", \"design\": " + design +
                     ", \"parameters\": " + parameters + "}");
}

// The message ParseSweepJob + PlanSweep throw for a sweep document, or "".
std::string ErrorOf(const json& document) {
  try {
    PlanSweep(ParseSweepJob(document, "."));
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "";
}

std::string ErrorOf(const std::string& design, const std::string& parameters) {
  return ErrorOf(TinySweep(design, parameters));
}

// Keeps the header and the first `records` records of a journal: what a kill leaves.
void CutJournal(const fs::path& path, int records) {
  std::istringstream in(ReadText(path));
  std::string line, kept;
  for (int n = 0; n <= records && std::getline(in, line); ++n) kept += line + "\n";
  std::ofstream(path, std::ios::trunc) << kept;
}

SweepRunOptions QuietOptions() {
  SweepRunOptions options;
  options.batch.workers = 2;
  options.batch.threads_per_run = 1;
  return options;
}

}  // namespace

TEST_CASE("sweep files: bad sections, keys and values are rejected naming the key",
          "[calibrate][sweep]") {
  const std::string oat = R"({"type": "oat"})";
  const std::string friction = R"([{"key": "contact.friction", "values": [0.3, 0.7]}])";
  CHECK(ErrorOf(oat, friction).empty());
  CHECK(ErrorOf(json::parse(R"({"design": {"type": "oat"}, "parameters": []})")) ==
        "base: required (a triaxcal run job, or the path of one)");
  CHECK(ErrorOf(json::parse(R"({"base": {}, "designs": {}})")) ==
        "unknown key 'designs' (allowed: base, design, parameters, output)");
  CHECK(ErrorOf(json::parse(R"({"base": 5, "design": {"type": "oat"}})")) ==
        "base = 5: must be a triaxcal run job (an object) or its path");
  CHECK(ErrorOf(json::parse(std::string(R"({"base": {"sample": {"porosity": 0.95}},
                                             "design": {"type": "oat"}, "parameters": )") +
                            friction + "}")) ==
        "base.sample.porosity = 0.95: must be in [0.2, 0.9]");
  CHECK(ErrorOf(json::parse(std::string(R"({"base": {"test": {"confining_kPa": [100, 200]}},
                                             "design": {"type": "oat"}, "parameters": )") +
                            friction + "}")) ==
        "base.test.confining_kPa: 2 pressures; a sweep point runs at one (give one, or sweep "
        "test.confining_kPa as a parameter)");
  CHECK(ErrorOf(R"({"type": "sobol"})", friction) ==
        "design.type = \"sobol\": must be \"oat\", \"grid\", \"lhs\" or \"morris\"");
  CHECK(ErrorOf(R"({"type": "grid", "points": 5})", friction) ==
        "design.points: not used by design type grid (lhs only)");
  CHECK(ErrorOf(R"({"type": "morris", "levels": 3})", R"([{"key": "contact.friction",
                  "min": 0.3, "max": 0.7}])") ==
        "design.levels = 3: must be even (Morris levels p; delta = p / (2 (p - 1)))");
  CHECK(ErrorOf(R"({"type": "lhs", "points": 1})", friction) ==
        "design.points = 1: must be an integer in [2, 10000]");
  CHECK(ErrorOf(oat, "[]") == "parameters = []: must be a non-empty list of parameter objects");
  CHECK_THAT(ErrorOf(oat, R"([{"key": "contact.knn", "values": [1]}])"),
             Catch::StartsWith("parameters[0].key = \"contact.knn\": must be one of "
                               "contact.friction, contact.kn_N_per_m, "));
  CHECK(ErrorOf(oat, R"([{"key": "contact.friction", "step": 0.1}])") ==
        "unknown key 'parameters[0].step' (allowed: key, values, min, max, levels, scale)");
  CHECK(ErrorOf(oat, R"([{"key": "contact.friction", "values": [0.3]},
                         {"key": "contact.friction", "values": [0.7]}])") ==
        "parameters[1].key = \"contact.friction\": repeats parameters[0].key");
  CHECK(ErrorOf(oat, R"([{"key": "contact.friction"}])") ==
        "parameters[0]: design type oat needs either \"values\" or \"min\", \"max\" and "
        "\"levels\"");
  CHECK(ErrorOf(oat, R"([{"key": "contact.friction", "min": 0.3, "max": 0.7}])") ==
        "parameters[0]: with min and max, design type oat needs \"levels\" (the number of "
        "values)");
  CHECK(ErrorOf(oat, R"([{"key": "contact.friction", "values": [0.5]}])") ==
        "parameters[0]: every value equals the base value 0.5 of base.contact.friction: the "
        "parameter would never move");
  CHECK(ErrorOf(oat, R"([{"key": "contact.friction", "values": [0.3, 0.3]}])") ==
        "parameters[0].values[1] = 0.3: repeats parameters[0].values[0]");
  CHECK(ErrorOf(R"({"type": "lhs"})", R"([{"key": "contact.friction", "min": 0.7,
                  "max": 0.3}])") == "parameters[0].min = 0.7: must be < parameters[0].max = 0.3");
  CHECK(ErrorOf(R"({"type": "lhs"})", R"([{"key": "contact.friction"}])") ==
        "parameters[0]: design type lhs needs \"min\" and \"max\"");
  CHECK(ErrorOf(R"({"type": "lhs"})", R"([{"key": "contact.friction", "min": 0.3, "max": 0.7,
                  "values": [0.4]}])") ==
        "parameters[0].values: not used by design type lhs (it samples the range min..max)");
  CHECK(ErrorOf(R"({"type": "morris"})", R"([{"key": "contact.kn_N_per_m", "min": 0,
                  "max": 1e5, "scale": "log"}])") ==
        "parameters[0].min = 0: must be > 0 on a log scale");
  CHECK(ErrorOf(oat, R"([{"key": "sample.generation_friction", "values": [0.1]}])").empty());
  // A point's value is checked by the run job's own rules, with the point named.
  CHECK(ErrorOf(R"({"type": "grid"})", R"([{"key": "sample.porosity", "values": [0.4, 0.95]}])") ==
        "point 1 (porosity = 0.95): base.sample.porosity = 0.95: must be in [0.2, 0.9]");
  CHECK(ErrorOf(R"({"type": "grid"})", R"([{"key": "contact.friction", "values": [-0.1, 0.3]}])") ==
        "point 0 (friction = -0.1): base.contact.friction = -0.1: must be in [0, 10]");
  const json no_output = json::parse(std::string("{\"base\": ") + kTinyBase +
                                     R"(, "design": {"type": "oat"}, "parameters": )" + friction +
                                     R"(, "output": {"point_files": false, "fields": true}})");
  CHECK(ErrorOf(no_output) ==
        "output.fields = true: needs output.point_files = true (fields are written into each "
        "point's folder)");
}

TEST_CASE("sweep files: repeated keys and a base given as a path", "[calibrate][sweep]") {
  TempDir dir("files");
  const std::string repeated =
      dir.Write("repeated.json", R"({"base": {}, "design": {"type": "oat", "type": "grid"}})");
  CHECK_THROWS_WITH(LoadSweepJob(repeated),
                    repeated + ": key 'design.type' appears twice in one object");
  dir.Write("base.json", kTinyBase);
  const std::string by_path = dir.Write("sweep.json", R"({"base": "base.json",
      "design": {"type": "grid"},
      "parameters": [{"key": "test.confining_kPa", "values": [50, 150]}]})");
  const SweepJob job = LoadSweepJob(by_path);
  CHECK(job.base.base.sample.diameter == 10e-3);
  const SweepPlan plan = PlanSweep(job);
  REQUIRE(plan.configs.size() == 2);
  CHECK(plan.configs[1].base.confining_stress == 150e3);
  CHECK(plan.configs[1].confining_stresses == std::vector<double>{150e3});
  const std::string missing = dir.Write("missing.json", R"({"base": "none.json",
      "design": {"type": "grid"}, "parameters": [{"key": "test.confining_kPa", "values": [50]}]})");
  CHECK_THROWS_WITH(
      LoadSweepJob(missing),
      Catch::StartsWith(missing + ": base = \"none.json\": " + (dir.path() / "none.json").string() +
                        ": cannot read the base job: No such file or directory"));
  // The resolved sweep parses back to the same plan.
  const SweepJob again = ParseSweepJob(ResolvedSweepJson(job), dir.path().string());
  CHECK(ResolvedSweepJson(again) == ResolvedSweepJson(job));
  CHECK(PlanSweep(again).fingerprint == plan.fingerprint);
}

TEST_CASE("sweep points: the base job with the keys set, dependent defaults follow",
          "[calibrate][sweep]") {
  const SweepPlan plan = PlanSweep(
      ParseSweepJob(TinySweep(R"({"type": "oat"})",
                              R"([{"key": "contact.kn_N_per_m", "values": [30000, 120000]},
                    {"key": "contact.bond_tensile_N", "values": [2]},
                    {"key": "sample.porosity", "values": [0.44]}])"),
                    "."));
  REQUIRE(plan.configs.size() == 5);
  CHECK(plan.configs[0].base.contact.linear.normal_stiffness == 6e4);
  // The walls take the contact stiffness unless the base sets theirs (config.h).
  CHECK(plan.configs[2].base.contact.linear.normal_stiffness == 1.2e5);
  CHECK(plan.configs[2].base.wall_contact.normal_stiffness == 1.2e5);
  // The shear strength defaults to the tensile one.
  CHECK(plan.configs[3].base.contact.bond.tensile == 2.0);
  CHECK(plan.configs[3].base.contact.bond.shear == 2.0);
  CHECK(plan.configs[3].base.sample.porosity == 0.45);
  CHECK(plan.configs[4].base.sample.porosity == 0.44);
  CHECK(plan.configs[4].base.contact.bond.tensile == 0.0);

  // The contact laws' keys: rolling resistance, and Hertz-Mindlin's G (MPa in the job, Pa in
  // the kernel), which the walls follow unless the base sets theirs.
  const SweepPlan laws = PlanSweep(
      ParseSweepJob(TinySweep(R"({"type": "grid"})",
                              R"([{"key": "contact.rolling_friction", "values": [0.1, 0.4]},
                    {"key": "contact.shear_modulus_MPa", "values": [250]}])"),
                    "."));
  REQUIRE(laws.configs.size() == 2);
  CHECK(laws.configs[1].base.contact.linear.rolling_friction == 0.4);
  CHECK(laws.configs[1].base.wall_contact.rolling_friction == 0.0);
  CHECK(laws.configs[1].base.contact.linear.shear_modulus == 250e6);
  CHECK(laws.configs[1].base.wall_contact.shear_modulus == 250e6);
}

TEST_CASE("a tiny OAT sweep: table, sensitivities, shared packing equal to a lone run, resume",
          "[calibrate][sweep]") {
  TempDir dir("oat");
  // Packings are made with each point's law and friction: the bond point (3) shares the base
  // point's (0), the friction points and the rolling point (4: prepared with its rolling
  // resistance) have their own.
  const SweepJob job = ParseSweepJob(
      TinySweep(R"({"type": "oat"})", R"([{"key": "contact.friction", "values": [0.3, 0.7]},
                                         {"key": "contact.bond_tensile_N", "values": [2]},
                                         {"key": "contact.rolling_friction", "values": [0.2]}])"),
      ".");
  const fs::path out = dir.path() / "out";
  const SweepOutcome first = RunSweep(job, out.string(), QuietOptions());
  CHECK(first.points == 5);
  CHECK(first.computed == 5);
  CHECK(first.completed == 5);
  CHECK(first.complete);
  for (const char* file :
       {"resolved.json", "base_resolved.json", "design.csv", "journal.jsonl", "table.csv",
        "sensitivity.csv", "sweep_summary.json", "points/point_0003/curve.csv",
        "points/point_0003/summary.json", "points/point_0003/resolved.json"}) {
    INFO(file);
    CHECK(fs::is_regular_file(out / file));
  }
  const std::string table = ReadText(out / "table.csv");
  std::string header = "point,friction,bond_tensile_N,rolling_friction";
  for (const std::string& r : SweepResponseNames()) header += "," + r;
  header += ",status,message\n";
  CHECK(table.substr(0, header.size()) == header);
  CHECK(std::count(table.begin(), table.end(), '\n') == 6);
  CHECK_THAT(table, Catch::Contains("\n2,0.7,0,0,"));
  CHECK_THAT(table, Catch::Contains("\n4,0.5,0,0.2,"));
  const std::string sensitivity = ReadText(out / "sensitivity.csv");
  CHECK_THAT(sensitivity, Catch::StartsWith("parameter,response,oat_slope_normalised,"
                                            "morris_mu_star,morris_sigma"));
  CHECK_THAT(sensitivity, Catch::Contains("\nfriction,peak_deviator_kPa,"));
  const json summary = json::parse(ReadText(out / "sweep_summary.json"));
  CHECK(summary["shared_packings"] == 1);
  CHECK(summary["complete"] == true);
  CHECK(summary[kBuildInfoKey] == json::parse(BuildInfoJson().dump()));

  // Point 3 was sheared on the shared packing, point 4 on its own: a lone run of either's
  // resolved job is identical.
  for (const char* point : {"points/point_0003", "points/point_0004"}) {
    INFO(point);
    const fs::path folder = out / point;
    const RunConfig lone = ParseRunConfig(json::parse(ReadText(folder / "resolved.json")));
    const kernel::TriaxialResult result = kernel::RunTriaxialTest(OptionsForConfining(lone, 0));
    REQUIRE(result.status == kernel::TriaxialStatus::kCompleted);
    CHECK(CurveCsv(result.curve) == ReadText(folder / "curve.csv"));
  }

  // What a kill after two points leaves: the rest is computed, the tables are the same bytes.
  CutJournal(out / "journal.jsonl", 2);
  fs::remove(out / "table.csv");
  const SweepOutcome resumed = RunSweep(job, out.string(), QuietOptions());
  CHECK(resumed.replayed == 2);
  CHECK(resumed.computed == 3);
  CHECK(ReadText(out / "table.csv") == table);
  CHECK(ReadText(out / "sensitivity.csv") == sensitivity);
  // Nothing left to do: everything replays.
  CHECK(RunSweep(job, out.string(), QuietOptions()).computed == 0);

  // Another base is another sweep: its journal is refused, and so is a foreign directory.
  const SweepJob other = ParseSweepJob(
      TinySweep(R"({"type": "oat"})", R"([{"key": "contact.friction", "values": [0.4]}])"), ".");
  CHECK_THROWS_AS(RunSweep(other, out.string(), QuietOptions()), JournalError);
  fs::create_directories(dir.path() / "used");
  std::ofstream(dir.path() / "used" / "notes.txt") << "mine";
  CHECK_THROWS_WITH(RunSweep(job, (dir.path() / "used").string(), QuietOptions()),
                    Catch::Contains("directory is not empty and holds no sweep journal"));
}

TEST_CASE("a failed point is journaled with its reason, the others run", "[calibrate][sweep]") {
  TempDir dir("failed");
  // The generation friction is searched ("auto"): porosity 0.25 is denser than the generator
  // reaches (refused after the frictionless attempt), 0.45 is reached within the tolerance this
  // ~100-sphere sample's scatter allows. About 1.5 s in all.
  const json document = json::parse(R"({"base": {
      "sample": {"diameter_mm": 10, "height_mm": 20, "porosity": 0.45,
                 "porosity_tolerance": 0.005},
      "test": {"confining_kPa": 100, "axial_strain_end_pct": 0.5, "measurement_radius_mm": 4}},
      "design": {"type": "grid"},
      "parameters": [{"key": "sample.porosity", "values": [0.25, 0.45]}]})");
  const SweepOutcome outcome =
      RunSweep(ParseSweepJob(document, "."), (dir.path() / "out").string(), QuietOptions());
  CHECK(outcome.failed == 1);
  CHECK(outcome.completed == 1);
  const std::string table = ReadText(dir.path() / "out" / "table.csv");
  CHECK_THAT(table, Catch::Contains("\n0,0.25,,,,,,,,,,,,,unreachable_porosity,\"sample.porosity = "
                                    "0.25 is denser than the compaction method reaches at 100 kPa "
                                    "with kn 60000 N/m: "));
  CHECK_THAT(table, Catch::Contains(",completed,\n"));
  CHECK_FALSE(fs::exists(dir.path() / "out" / "sensitivity.csv"));  // grids have none
}

namespace {

// Six points at a low inertial number (~0.3 s each, one at a time), so that a signal sent after
// the first points lands mid-sweep.
const char* const kSlowSweep = R"({"base": {
      "sample": {"diameter_mm": 10, "height_mm": 20, "porosity": 0.45, "generation_friction": 0.3},
      "test": {"confining_kPa": 100, "axial_strain_end_pct": 1, "measurement_radius_mm": 4,
               "inertial_number": 0.00025}},
      "design": {"type": "grid"},
      "parameters": [{"key": "contact.friction", "values": [0.3, 0.4, 0.5, 0.6, 0.7, 0.8]}]})";

// Starts `triaxcal sweep <sweep> --out <out>` (one worker, one thread; stderr to `err`) and
// returns its pid once its journal has `lines` lines (header included); fails the test if it
// exits first or takes over 60 s.
pid_t StartSweepUntilJournaled(const std::string& sweep, const fs::path& out,
                               const std::string& err, int lines) {
  const pid_t child = StartTriaxcal({"sweep", sweep, "--out", out.string(), "--workers", "1", "--threads", "1"}, err);
  REQUIRE(child >= 0);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  int status = 0;
  bool exited = false;
  while (std::chrono::steady_clock::now() < deadline) {
    std::istringstream journal(ReadText(out / "journal.jsonl"));
    int count = 0;
    for (std::string line; std::getline(journal, line);) ++count;
    if (count >= lines) break;
    if (waitpid(child, &status, WNOHANG) == child) {
      exited = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  REQUIRE_FALSE(exited);
  return child;
}

}  // namespace

TEST_CASE("triaxcal sweep: killed with SIGKILL mid-sweep, resumed, the same table",
          "[calibrate][sweep]") {
  TempDir dir("kill");
  const std::string sweep = dir.Write("sweep.json", kSlowSweep);
  const fs::path killed = dir.path() / "killed", fresh = dir.path() / "fresh";
  // Kill once two points are journaled (header + 2 lines).
  const pid_t child = StartSweepUntilJournaled(sweep, killed, "/dev/null", 3);
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  REQUIRE(WIFSIGNALED(status));
  const int records =
      static_cast<int>(ReadJournal((killed / "journal.jsonl").string()).records.size());
  CHECK(records >= 2);
  CHECK(records < 6);
  CHECK_FALSE(fs::exists(killed / "table.csv"));

  CHECK(RunTriaxcalToLog("sweep " + sweep + " --out " + killed.string(),
                         dir.path() / "resumed.log") == 0);
  CHECK_THAT(ReadText(dir.path() / "resumed.log"),
             Catch::Contains("resuming: " + std::to_string(records) + " of 6 points"));
  CHECK(RunTriaxcalToLog("sweep " + sweep + " --out " + fresh.string() + " --quiet",
                         dir.path() / "fresh.log") == 0);
  CHECK(ReadText(killed / "table.csv") == ReadText(fresh / "table.csv"));
}

TEST_CASE(
    "triaxcal sweep: SIGTERM or SIGHUP stops after the points in flight, exits 128 + it, "
    "resumes",
    "[calibrate][sweep]") {
  const auto [signal_number, exit_code] =
      GENERATE(table<int, int>({std::make_tuple(SIGTERM, 143), std::make_tuple(SIGHUP, 129)}));
  INFO("signal " << signal_number);
  TempDir dir("term");
  const std::string sweep = dir.Write("sweep.json", kSlowSweep);
  const fs::path out = dir.path() / "out";
  const std::string err = (dir.path() / "stderr.txt").string();
  // The signal once one point is journaled (header + 1 line).
  const pid_t child = StartSweepUntilJournaled(sweep, out, err, 2);
  kill(child, signal_number);
  int status = 0;
  waitpid(child, &status, 0);
  INFO(ReadText(err));
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == exit_code);
  CHECK_THAT(ReadText(err), Catch::Contains("stopped on request"));
  const int records =
      static_cast<int>(ReadJournal((out / "journal.jsonl").string()).records.size());
  CHECK(records >= 1);
  CHECK(records < 6);
  CHECK(RunTriaxcalToLog("sweep " + sweep + " --out " + out.string(), dir.path() / "resumed.log") ==
        0);
  CHECK_THAT(ReadText(dir.path() / "resumed.log"),
             Catch::Contains("resuming: " + std::to_string(records) + " of 6 points"));
}

TEST_CASE("triaxcal sweep: a folder to resume with a symbolic link inside exits 2",
          "[calibrate][sweep]") {
  TempDir dir("sweep_links");
  const std::string sweep = dir.Write(
      "sweep.json",
      TinySweep(R"({"type": "grid"})", R"([{"key": "contact.friction", "values": [0.3, 0.5]}])")
          .dump());
  const fs::path out = dir.path() / "out";
  fs::create_directories(out);
  dir.Write("out/journal.jsonl", "");
  fs::create_directory(dir.path() / "elsewhere");
  fs::create_symlink(dir.path() / "elsewhere", out / "points");
  const fs::path log = dir.path() / "log.txt";
  // Before: the points' outputs were written into elsewhere/.
  CHECK(RunTriaxcalToLog("sweep " + sweep + " --out " + out.string(), log) == 2);
  CHECK_THAT(ReadText(log), Catch::Contains((out / "points").string() + " is a symbolic link"));
  CHECK(fs::is_empty(dir.path() / "elsewhere"));
  CHECK(ReadText(out / "journal.jsonl").empty());
}

}  // namespace triaxcal::calibrate
