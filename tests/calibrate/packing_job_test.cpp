// Packings in and out of `triaxcal run` (sample.packing_file, calibrate/output/packing_output.h):
// the job keys and their messages, the packing every run writes, the walls written with each field
// snapshot, and a run that shears a packing read back from those files.
#include <catch2/catch.hpp>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "calibrate/job/config.h"
#include "tests/calibrate/test_support.h"

namespace triaxcal::calibrate {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::Outcome;
using testing::ReadText;
using testing::RunTriaxcal;
using testing::TempDir;

// The message ParseRunConfig throws for `text` (with `prefix`), or "" if it parses.
std::string ParseError(const std::string& text, const std::string& prefix = "") {
  try {
    ParseRunConfig(json::parse(text), prefix);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

// The message LoadRunConfig throws for the job file at `path`, or "".
std::string LoadError(const std::string& path) {
  try {
    LoadRunConfig(path);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

// A tiny sample (10 x 20 mm, ~150 spheres) to 1 % strain with snapshots at 0 and 1 %: under a
// second.
const char* const kTinyJob = R"({
  "sample": {"diameter_mm": 10, "height_mm": 20, "porosity": 0.45, "generation_friction": 0.3},
  "test": {"confining_kPa": 100, "axial_strain_end_pct": 1, "measurement_radius_mm": 4,
           "snapshot_strains_pct": [0, 1], "field_formats": ["csv"]},
  "engine": {"threads": 1}})";

// The same test on a packing file; `sample` adds the packing keys.
std::string JobOnPacking(const std::string& sample) {
  return R"({"sample": {"diameter_mm": 10, "height_mm": 20, )" + sample + R"(},
  "test": {"confining_kPa": 100, "axial_strain_end_pct": 1, "measurement_radius_mm": 4,
           "snapshot_strains_pct": []},
  "engine": {"threads": 1}})";
}

}  // namespace

TEST_CASE("the packing keys of a run job: parsed, echoed, and refused with key and rule",
          "[calibrate][config][packing_io]") {
  const RunConfig plain = ParseRunConfig(json::object());
  CHECK(plain.packing_source.file.empty());
  CHECK_FALSE(ResolvedJson(plain)["sample"].contains("packing_file"));

  const RunConfig c = ParseRunConfig(json::parse(R"({"sample": {
      "packing_file": "p.csv", "packing_format": "csv",
      "packing_walls": {"lateral_radius_mm": 5, "bottom_z_mm": -1, "top_z_mm": 9.5},
      "packing_recentre": true}})"));
  CHECK(c.packing_source.file == "p.csv");
  CHECK(c.packing_source.format == kernel::PackingFormat::kCsv);
  CHECK(c.packing_source.placement.walls_given);
  CHECK(c.packing_source.placement.walls.lateral_radius == 5e-3);
  CHECK(c.packing_source.placement.walls.bottom_z == -1e-3);
  CHECK(c.packing_source.placement.recentre);
  const json resolved = ResolvedJson(c)["sample"];
  CHECK(resolved["packing_file"] == "p.csv");
  CHECK(resolved["packing_format"] == "csv");
  CHECK(resolved["packing_walls"]["top_z_mm"] == 9.5);
  CHECK(resolved["packing_recentre"] == true);
  CHECK(resolved["packing_max_overlap_pct"] == 5.0);
  CHECK(ResolvedJson(ParseRunConfig(ResolvedJson(c))) == ResolvedJson(c));
  CHECK(ResolvedJson(ParseRunConfig(json::parse(
            R"({"sample": {"packing_file": "p.data", "packing_format": "liggghts_data"}})")))
            ["sample"]["packing_walls"] == "extent");

  CHECK(ParseError(R"({"sample": {"packing_file": "p.csv"}})") ==
        "sample.packing_format: required with sample.packing_file (must be one of "
        "liggghts_data, csv, yade_text, triaxcal)");
  CHECK(ParseError(R"({"sample": {"packing_file": "p.csv", "packing_format": "xyz"}})") ==
        "sample.packing_format = \"xyz\": must be one of liggghts_data, csv, yade_text, triaxcal");
  CHECK(ParseError(R"({"sample": {"packing_file": "p.csv", "packing_format": "csv",
        "packing_max_overlap_pct": 0}})") ==
        "sample.packing_max_overlap_pct = 0: must be in (0, 50]");
  CHECK(ParseError(R"({"sample": {"packing_format": "csv"}})") ==
        "sample.packing_format = \"csv\": needs sample.packing_file");
  CHECK(ParseError(R"({"sample": {"packing_file": 3, "packing_format": "csv"}})") ==
        "sample.packing_file = 3: must be a path (relative to the job file's directory), or null");
  CHECK(ParseError(R"({"sample": {"packing_file": "p.csv", "packing_format": "csv",
        "packing_walls": {"lateral_radius_mm": 5, "bottom_z_mm": 0}}})") ==
        "sample.packing_walls.top_z_mm: required in sample.packing_walls");
  CHECK(ParseError(R"({"sample": {"packing_file": "p.csv", "packing_format": "csv",
        "packing_walls": {"lateral_radius_mm": 5, "bottom_z_mm": 0, "top_z_mm": 0}}})") ==
        "sample.packing_walls.top_z_mm = 0: must be > sample.packing_walls.bottom_z_mm = 0");
  CHECK_THAT(ParseError(R"({"sample": {"packing_file": "p.csv", "packing_format": "csv",
        "packing_walls": {"radius_mm": 5}}})"),
             Catch::StartsWith("unknown key 'sample.packing_walls.radius_mm'"));
  CHECK(ParseError(R"({"sample": {"packing_file": "p.csv", "packing_format": "csv",
        "packing_walls": "auto"}})") ==
        "sample.packing_walls = \"auto\": must be \"extent\" or an object with "
        "lateral_radius_mm, bottom_z_mm, top_z_mm");
  // Calibrations and sweeps (nested jobs) prepare their own packings.
  CHECK(ParseError(R"({"sample": {"packing_file": "p.csv", "packing_format": "csv"}})",
                   "simulation") ==
        "simulation.sample.packing_file = \"p.csv\": only triaxcal run jobs read packing files "
        "(this job prepares its own)");
}

TEST_CASE("a job's packing file is read relative to the job, checked against the job",
          "[calibrate][config][packing_io]") {
  TempDir dir("packing_job");
  fs::create_directories(dir.path() / "data");
  dir.Write("data/p.data",
            "title\n\n2 atoms\n\nAtoms # granular\n\n"
            "1 1 2.0e-3 2650 0 0 1e-3\n"
            "2 1 2.0e-3 2650 0 0 3.02e-3\n");
  const std::string job = dir.Write(
      "job.json",
      JobOnPacking(R"("packing_file": "data/p.data", "packing_format": "liggghts_data")"));
  const RunConfig c = LoadRunConfig(job);
  REQUIRE(c.base.packing != nullptr);
  CHECK(c.base.packing->radii.size() == 2);
  CHECK(c.base.porosity_from_packing);
  // The file's density is the sample's.
  CHECK(c.base.sample.particle_density == 2650.0);
  CHECK(c.base.packing->particle_density == 2650.0);
  CHECK(ResolvedJson(c)["sample"]["packing_file"] == (dir.path() / "data/p.data").string());

  const std::string conflict =
      dir.Write("conflict.json", JobOnPacking(R"("packing_file": "data/p.data",
      "packing_format": "liggghts_data", "particle_density_kg_m3": 2700)"));
  CHECK_THAT(LoadError(conflict),
             Catch::Contains("sample.particle_density_kg_m3 = 2700: the packing file") &&
                 Catch::Contains("gives 2650"));

  dir.Write("data/big.csv", "x_mm,y_mm,z_mm,radius_mm\n0,0,1,1\n0,0,4,1.6\n");
  const std::string big = dir.Write(
      "big.json", JobOnPacking(R"("packing_file": "data/big.csv", "packing_format": "csv")"));
  CHECK(LoadError(big) == big + ": sample.packing_file = \"data/big.csv\": " +
                              (dir.path() / "data/big.csv").string() +
                              " line 3: radius 0.0016 m is outside the sample's radius bounds "
                              "[0.00085, 0.00141] m (+/- 0.1 %) (sample.radius_min_mm, "
                              "sample.radius_max_mm)");
  const std::string missing = dir.Write(
      "missing.json", JobOnPacking(R"("packing_file": "nope.csv", "packing_format": "csv")"));
  CHECK_THAT(LoadError(missing), Catch::Contains("nope.csv: cannot read the packing file"));
}

TEST_CASE("triaxcal run writes its packing and the walls, and the packing read back shears alike",
          "[calibrate][run_command][packing_io]") {
  TempDir dir("packing_run");
  const std::string job = dir.Write("tiny.json", kTinyJob);
  const fs::path out = dir.path() / "out";
  const Outcome first = RunTriaxcal(dir, "run " + job + " --out " + out.string() + " --quiet");
  REQUIRE(first.exit_code == 0);
  for (const char* name : {"packing.data", "packing.csv", "packing_yade.txt", "packing.triaxcal",
                           "packing.walls.json"}) {
    INFO(name);
    CHECK(fs::is_regular_file(out / "packing" / name));
  }
  const json walls = json::parse(ReadText(out / "packing" / "packing.walls.json"));
  CHECK(walls["format"] == "triaxcal-walls/1");
  // The packing just before shearing is the state of the first snapshot (0 %).
  const json walls0 = json::parse(ReadText(out / "fields" / "walls_0pct.json"));
  const json walls1 = json::parse(ReadText(out / "fields" / "walls_1pct.json"));
  for (const char* key : {"lateral_radius_mm", "bottom_z_mm", "top_z_mm", "height_mm"}) {
    INFO(key);
    CHECK(walls0[key] == walls[key]);
  }
  // The platens close by 1 % of the height between the two snapshots.
  CHECK(walls1["height_mm"].get<double>() ==
        Approx(0.99 * walls0["height_mm"].get<double>()).epsilon(1e-3));

  // Shear the written packing again, read from each SI format with the same walls: the spheres
  // are the same doubles, so the curves are the same bytes. This sample's few wall contacts
  // carry 100 kPa with overlaps up to ~5.3 % of a radius, hence the wider overlap limit.
  const std::string walls_keys = R"("packing_max_overlap_pct": 10, )" +
                                 std::string(R"("packing_walls": {"lateral_radius_mm": )") +
                                 walls["lateral_radius_mm"].dump() + R"(, "bottom_z_mm": )" +
                                 walls["bottom_z_mm"].dump() + R"(, "top_z_mm": )" +
                                 walls["top_z_mm"].dump() + "}";
  std::string reference;
  for (const auto& [file, format] :
       {std::pair{"packing.data", "liggghts_data"}, std::pair{"packing_yade.txt", "yade_text"},
        std::pair{"packing.csv", "csv"}}) {
    INFO(format);
    const std::string again =
        dir.Write(std::string("again_") + format + ".json",
                  JobOnPacking(std::string(R"("packing_file": "out/packing/)") + file +
                               R"(", "packing_format": ")" + format + R"(", )" + walls_keys));
    const fs::path out2 = dir.path() / (std::string("out_") + format);
    const Outcome second =
        RunTriaxcal(dir, "run " + again + " --out " + out2.string() + " --quiet");
    REQUIRE(second.exit_code == 0);
    const json summary = json::parse(ReadText(out2 / "summary.json"));
    CHECK(summary["status"] == "completed");
    CHECK(summary["particles"] == walls["particles"]);
    // The porosity as read is the written packing's (walls through mm: to rounding).
    CHECK(summary["porosity_generated"].get<double>() ==
          Approx(walls["porosity"].get<double>()).epsilon(1e-9));
    const std::string curve = ReadText(out2 / "curve.csv");
    if (std::string(format) == "csv") continue;  // mm: an ulp off, so not the same bytes
    if (reference.empty()) reference = curve;
    CHECK(curve == reference);
  }
  // The own format carries its walls.
  const std::string own = dir.Write(
      "again_triaxcal.json",
      JobOnPacking(R"("packing_file": "out/packing/packing.triaxcal", "packing_format": "triaxcal",
                   "packing_max_overlap_pct": 10)"));
  const fs::path out3 = dir.path() / "out_triaxcal";
  REQUIRE(RunTriaxcal(dir, "run " + own + " --out " + out3.string() + " --quiet").exit_code == 0);
  CHECK(json::parse(ReadText(out3 / "summary.json"))["porosity_generated"].get<double>() ==
        Approx(walls["porosity"].get<double>()).epsilon(1e-12));
}

TEST_CASE("triaxcal run refuses a broken packing file with exit 2 and writes nothing",
          "[calibrate][run_command][packing_io]") {
  TempDir dir("packing_bad");
  dir.Write("nan.csv", "x_mm,y_mm,z_mm,radius_mm\n0,0,1,1\n0,0,nan,1\n");
  const std::string job =
      dir.Write("job.json", JobOnPacking(R"("packing_file": "nan.csv", "packing_format": "csv")"));
  const fs::path out = dir.path() / "out";
  const Outcome outcome = RunTriaxcal(dir, "run " + job + " --out " + out.string());
  CHECK(outcome.exit_code == 2);
  CHECK_THAT(outcome.err, Catch::Contains("sample.packing_file = \"nan.csv\": " +
                                          (dir.path() / "nan.csv").string() +
                                          " line 3: z_mm = \"nan\" is not a finite number"));
  CHECK_FALSE(fs::exists(out));
}

}  // namespace triaxcal::calibrate
