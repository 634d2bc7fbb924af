// Tests of `triaxcal import-lab` through the real executable: a user's CSV in MPa and strain
// fractions comes out as a triaxcal-lab-test/1 pair that LoadLabTest reads in kPa and %; every
// kind of bad input exits 2, names the option, column or value, and writes nothing; and a
// calibration job fits an imported test.
#include <algorithm>
#include <catch2/catch.hpp>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "calibrate/io/sha256.h"
#include "calibrate/lab/lab_data.h"
#include "tests/calibrate/test_support.h"

namespace triaxcal::calibrate {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::Outcome;
using testing::ReadText;
using testing::RunTriaxcal;
using testing::TempDir;

// A drained test as a spreadsheet exports it: quoted headers with units, a column the format
// does not use, strains as fractions, stresses in MPa, a CRLF line ending and a trailing blank
// line. Row 3 repeats the strain of row 2 (stress relaxing at one strain: allowed).
const char* const kDrainedMpaFractionCsv =
    "\"time (s)\",\"eps_a (-)\",\"q (MPa)\",\"eps_v (-)\",\"cell (MPa)\"\r\n"
    "0,0,0,0,0.3\n"
    "10,0.0025,0.125,0.0005,0.3\n"
    "20,0.0025,0.12,0.0005,0.3\n"
    "30,0.01,0.25,0.001,0.3\n"
    "40,0.05,0.3,-0.004,0.3\n"
    "\n";

std::string DrainedMaps() {
  return " --map axial_strain_pct='eps_a (-)' --map deviator_kPa='q (MPa)'"
         " --map volumetric_strain_pct='eps_v (-)'";
}

std::string ImportDrained(const std::string& csv, const std::string& out) {
  return "import-lab " + csv + " --out " + out +
         " --test-id CID-100 --drainage drained --confining-kPa 100 --void-ratio 0.72"
         " --strain-unit fraction --stress-unit MPa" +
         DrainedMaps();
}

TEST_CASE("triaxcal import-lab: a CSV in MPa and fractions loads in kPa and percent",
          "[calibrate][import_lab]") {
  TempDir dir("import_lab_round_trip");
  const std::string csv = dir.Write("export.csv", kDrainedMpaFractionCsv);
  const std::string out = (dir.path() / "my_lab").string();
  const Outcome o = RunTriaxcal(dir, ImportDrained(csv, out));
  INFO(o.err);
  REQUIRE(o.exit_code == 0);
  CHECK(o.err.empty());  // plausible units: no warning
  CHECK_THAT(o.out, Catch::Contains("{\"lab_metadata\": \"" + out + "/CID-100.json\"}"));

  const LabTest test = LoadLabTest(out + "/CID-100.json");
  CHECK(test.test_id == "CID-100");
  CHECK(test.drainage == Drainage::kDrained);
  CHECK(test.confining_kPa == 100.0);
  CHECK(test.mean_effective_initial_kPa == 100.0);
  CHECK(test.void_ratio_initial == 0.72);
  CHECK_FALSE(test.relative_density_pct.has_value());
  CHECK(test.axial_strain_pct == std::vector<double>{0.0, 0.25, 0.25, 1.0, 5.0});
  CHECK(test.deviator_kPa == std::vector<double>{0.0, 125.0, 120.0, 250.0, 300.0});
  CHECK(test.volumetric_strain_pct == std::vector<double>{0.0, 0.05, 0.05, 0.1, -0.4});
  CHECK(test.excess_pore_pressure_kPa.empty());
  // Only three columns; the unmapped ones are not carried.
  CHECK(ReadText(out + "/CID-100.csv")
            .rfind("axial_strain_pct,deviator_kPa,volumetric_strain_pct\n0,0,0\n0.25,125,0.05\n",
                   0) == 0);
  // Private data: provenance and licence not stated, said so; every key written, so the pair
  // also passes the published data sets' complete-key check.
  CHECK(test.data_set == kPrivateDataSet);
  CHECK(test.licence == kPrivateNotStated);
  CHECK(test.source == kPrivateNotStated);
  CHECK(test.source_file == "export.csv");
  CHECK(test.source_sha256 == Sha256Hex(kDrainedMpaFractionCsv));
  CHECK(test.columns.at("deviator_kPa") ==
        "column 'q (MPa)' of export.csv (MPa), MPa x 1000 = kPa");
  CHECK_NOTHROW(LoadLabTest(out + "/CID-100.json", LabMetadataKeys::kComplete));
  const json metadata = json::parse(ReadText(out + "/CID-100.json"));
  CHECK(metadata["conversion"][0] ==
        "imported by triaxcal import-lab from export.csv: header on line 1, 5 data rows (lines "
        "2-6), every row kept, in order");
  CHECK(fs::directory_iterator(out) != fs::directory_iterator());
  std::vector<std::string> written;
  for (const auto& entry : fs::directory_iterator(out)) {
    written.push_back(entry.path().filename().string());
  }
  std::sort(written.begin(), written.end());
  CHECK(written == std::vector<std::string>{"CID-100.csv", "CID-100.json"});  // no .tmp left
}

TEST_CASE("triaxcal import-lab: an undrained logger file in Pa with a preamble",
          "[calibrate][import_lab]") {
  TempDir dir("import_lab_undrained");
  // Semicolons, two preamble lines, pore pressure and p' in Pa, dry density and Gs instead of
  // e0, volumetric strain with dilation positive (given as a check that it stays ~0).
  const std::string csv = dir.Write("logger.txt",
                                    "Triaxial logger v2\n"
                                    "specimen U-7\n"
                                    "ea_pct;q_Pa;u_Pa;p_Pa;ev_pct\n"
                                    "0;0;0;200000;0\n"
                                    "0.5;150000;40000;210000;0.01\n"
                                    "2;180000;90000;170000;-0.02\n");
  const std::string out = (dir.path() / "lab").string();
  const Outcome o = RunTriaxcal(
      dir, "import-lab " + csv + " --out " + out +
               " --test-id U-7 --drainage undrained --confining-kPa 200 --stress-unit Pa"
               " --delimiter semicolon --skip-lines 2 --dry-density-g-cm3 1.5"
               " --specific-gravity 2.7 --volumetric-strain-positive dilation"
               " --material 'silty sand, site B' --licence 'internal, not for release'"
               " --map axial_strain_pct=ea_pct --map deviator_kPa=q_Pa"
               " --map excess_pore_pressure_kPa=u_Pa --map mean_effective_kPa=p_Pa"
               " --map volumetric_strain_pct=ev_pct");
  INFO(o.err);
  REQUIRE(o.exit_code == 0);
  const LabTest test = LoadLabTest(out + "/U-7.json");
  CHECK(test.drainage == Drainage::kUndrained);
  CHECK(test.deviator_kPa == std::vector<double>{0.0, 150.0, 180.0});
  CHECK(test.excess_pore_pressure_kPa == std::vector<double>{0.0, 40.0, 90.0});
  CHECK(test.mean_effective_kPa == std::vector<double>{200.0, 210.0, 170.0});
  CHECK(test.volumetric_strain_pct == std::vector<double>{0.0, -0.01, 0.02});
  CHECK(test.mean_effective_initial_kPa == 200.0);  // the first p'
  // e0 = Gs rho_w / rho_d - 1 = 2.7 / 1.5 - 1 = 0.8.
  REQUIRE(test.void_ratio_initial.has_value());
  CHECK(*test.void_ratio_initial == Approx(0.8).epsilon(1e-12));
  CHECK(test.dry_density_g_cm3 == 1.5);
  CHECK(test.specific_gravity == 2.7);
  CHECK(test.material == "silty sand, site B");
  CHECK(test.licence == "internal, not for release");
  CHECK(test.attribution == kPrivateNotStated);
}

TEST_CASE("triaxcal import-lab: bad input exits 2, names what is wrong and writes nothing",
          "[calibrate][import_lab]") {
  TempDir dir("import_lab_bad");
  const std::string good = dir.Write("export.csv", kDrainedMpaFractionCsv);
  const std::string text_cell = dir.Write(
      "text_cell.csv", "eps_a (-),q (MPa),eps_v (-)\n0,0,0\n0.01,abc,0.001\n0.02,0.3,0.002\n");
  const std::string unloading = dir.Write(
      "unloading.csv", "eps_a (-),q (MPa),eps_v (-)\n0,0,0\n0.02,0.3,0.002\n0.015,0.1,0.001\n");
  const std::string short_row =
      dir.Write("short_row.csv", "eps_a (-),q (MPa),eps_v (-)\n0,0,0\n0.01,0.2\n");
  const std::string two_tables =
      dir.Write("two_tables.csv", "eps_a (-),q (MPa),eps_v (-)\n0,0,0\n0.01,0.2,0\n\n0.02,0.3,0\n");
  const std::string one_row = dir.Write("one_row.csv", "eps_a (-),q (MPa),eps_v (-)\n0,0,0\n");
  const std::string out = (dir.path() / "out").string();
  const std::string base = " --out " + out + " --strain-unit fraction --stress-unit MPa";
  const std::string test = " --test-id T1 --drainage drained --confining-kPa 100";

  const std::vector<std::pair<std::string, std::string>> cases = {
      {good + base + test +
           " --map axial_strain_pct='eps_a (-)' --map deviator_kPa=q_kPa"
           " --map volumetric_strain_pct='eps_v (-)'",
       "import-lab --map deviator_kPa=q_kPa: " + good +
           ":1 has no column 'q_kPa' (its columns: 'time (s)', 'eps_a (-)', 'q (MPa)', "
           "'eps_v (-)', 'cell (MPa)')"},
      {text_cell + base + test + DrainedMaps(),
       text_cell + ":3: column 'q (MPa)' (--map deviator_kPa=q (MPa)) = 'abc': not a finite "
                   "number"},
      {unloading + base + test + DrainedMaps(),
       unloading + ":4: axial strain (column 'eps_a (-)') decreases from 2 % to 1.5 %"},
      {short_row + base + test + DrainedMaps(),
       short_row + ":3: 2 cells, but column 'eps_v (-)' (--map volumetric_strain_pct=eps_v (-)) "
                   "is cell 3"},
      {two_tables + base + test + DrainedMaps(), two_tables + ":4: blank line inside the data"},
      {one_row + base + test + DrainedMaps(), one_row + ": 1 data rows"},
      {good + base + test + " --map axial_strain_pct='eps_a (-)' --map deviator_kPa='q (MPa)'",
       "import-lab: drained test needs --map volumetric_strain_pct=<column of " + good + ">"},
      {good + base + " --test-id T1 --drainage undrained --confining-kPa 100" + DrainedMaps(),
       "undrained test needs --map excess_pore_pressure_kPa="},
      {good + base + test + DrainedMaps() + " --stress-unit psi",
       "import-lab --stress-unit psi: must be one of kPa, MPa, Pa"},
      {good + base + test + DrainedMaps() + " --strain-unit percent",
       "import-lab --strain-unit percent: must be one of pct, fraction"},
      {good + base + test + DrainedMaps() + " --map q_kPa=q",
       "import-lab --map q_kPa=q: unknown format column 'q_kPa' (known: axial_strain_pct, "
       "deviator_kPa"},
      {good + base + test + DrainedMaps() + " --map deviator_kPa=cell",
       "import-lab --map deviator_kPa=cell: deviator_kPa is already mapped to 'q (MPa)'"},
      {good + base + test + DrainedMaps() + " --map mean_effective_kPa='q (MPa)'",
       "import-lab --map mean_effective_kPa=q (MPa): column 'q (MPa)' is already mapped to "
       "deviator_kPa"},
      {good + base + test + DrainedMaps() + " --drainage partially",
       "import-lab --drainage partially: must be one of drained, undrained"},
      {good + base + " --drainage drained --confining-kPa 100" + DrainedMaps(),
       "import-lab: --test-id ID is required"},
      {good + base + " --test-id ../T1 --drainage drained --confining-kPa 100" + DrainedMaps(),
       "import-lab --test-id '../T1': must be 1-100 letters, digits"},
      {good + base + " --test-id T1 --drainage drained" + DrainedMaps(),
       "import-lab: --confining-kPa P is required"},
      {good + base + " --test-id T1 --drainage drained --confining-kPa -5" + DrainedMaps(),
       "import-lab --confining-kPa -5: must be a finite number > 0"},
      {good + base + test + DrainedMaps() +
           " --void-ratio 0.5 --dry-density-g-cm3 1.5"
           " --specific-gravity 2.7",
       "import-lab --void-ratio 0.5: contradicts --dry-density-g-cm3 1.5 with "
       "--specific-gravity 2.7, which give e0 = 0.8"},
      {good + base + test + DrainedMaps() + " --colour red",
       "import-lab: unknown argument '--colour'"},
      {good + base + test + DrainedMaps() + " --skip-lines 9",
       "import-lab --skip-lines 9: " + good + " has no header on line 10"},
      {(dir.path() / "none.csv").string() + base + test + DrainedMaps(), "none.csv: cannot read"},
  };
  for (const auto& [args, message] : cases) {
    INFO(args);
    const Outcome o = RunTriaxcal(dir, "import-lab " + args);
    CHECK(o.exit_code == 2);
    CHECK_THAT(o.err, Catch::Contains(message));
    CHECK_FALSE(fs::exists(out));
  }

  // Existing files are kept unless --replace.
  REQUIRE(RunTriaxcal(dir, "import-lab " + good + base + test + DrainedMaps()).exit_code == 0);
  const std::string before = ReadText(out + "/T1.json");
  Outcome o = RunTriaxcal(
      dir, "import-lab " + good + base + test + DrainedMaps() + " --material 'dense sand'");
  CHECK(o.exit_code == 2);
  CHECK_THAT(o.err, Catch::Contains(out + "/T1.json: exists"));
  CHECK(ReadText(out + "/T1.json") == before);
  o = RunTriaxcal(dir, "import-lab " + good + base + test + DrainedMaps() +
                           " --material 'dense sand' --replace");
  CHECK(o.exit_code == 0);
  CHECK(LoadLabTest(out + "/T1.json").material == "dense sand");

  // Strains in % that never reach 0.5 %: written, with a warning naming the likely fix.
  o = RunTriaxcal(dir, "import-lab " + good + " --out " + (dir.path() / "w").string() +
                           " --stress-unit MPa" + test + DrainedMaps());
  CHECK(o.exit_code == 0);
  CHECK_THAT(o.err, Catch::Contains("warning: axial strain ends at 0.05 %: if the column is a "
                                    "fraction (0.01 = 1 %), add --strain-unit fraction"));

  o = RunTriaxcal(dir, "import-lab --help");
  CHECK(o.exit_code == 0);
  CHECK_THAT(o.out, Catch::Contains("Usage: triaxcal import-lab [OPTIONS] csv-file"));
  CHECK_THAT(o.out, Catch::Contains("  --map C=NAME"));
}

// A 1-evaluation calibration on an imported test: the job names the file as it names a shipped
// one, and fits it (a 12 x 24 mm sample, ~250 spheres, to 1 %: a few seconds).
TEST_CASE("triaxcal import-lab: a calibration job fits an imported test",
          "[calibrate][import_lab]") {
  TempDir dir("import_lab_calibrate");
  const std::string csv = dir.Write("export.csv", kDrainedMpaFractionCsv);
  const std::string lab = (dir.path() / "lab").string();
  REQUIRE(RunTriaxcal(dir, ImportDrained(csv, lab)).exit_code == 0);
  const std::string job = dir.Write("job.json", R"({
    "simulation": {"sample": {"diameter_mm": 12, "height_mm": 24, "generation_friction": 0.3,
                              "porosity_tolerance": 0.01},
                   "test": {"axial_strain_end_pct": 1, "measurement_radius_mm": 5}},
    "densities": [{"name": "as_built", "porosity": 0.42}],
    "conditions": [{"lab_metadata": "lab/CID-100.json"}],
    "parameters": {"friction": {"initial": 0.5, "lower": 0.1, "upper": 1.0}},
    "optimizer": {"local_algorithm": "bobyqa", "max_evaluations": 1},
    "identifiability": {"enabled": false}
  })");
  const std::string out = (dir.path() / "calibration").string();
  const Outcome o = RunTriaxcal(dir, "calibrate " + job + " --out " + out + " --quiet");
  INFO(o.err);
  REQUIRE(o.exit_code == 0);
  CHECK_THAT(ReadText(out + "/conditions.csv"), Catch::Contains("private_CID-100"));
  CHECK(fs::exists(fs::path(out) / "fit" / "private_CID-100" / "curve.csv"));
}

TEST_CASE("SHA-256 of the import's source file matches the standard's test vectors",
          "[calibrate][import_lab]") {
  CHECK(Sha256Hex("") == "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  CHECK(Sha256Hex("abc") == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  // Two blocks: the padding spills into a second one.
  CHECK(Sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq") ==
        "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  CHECK(Sha256Hex(std::string(1000000, 'a')) ==
        "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

}  // namespace
}  // namespace triaxcal::calibrate
