// Tests of calibrate/lab_data: the shipped data sets load with the right counts and values, bad
// files are rejected with file:line messages, and the curve helpers give known answers.
#include "calibrate/lab/lab_data.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

const std::string kSourceDir = TRIAXCAL_SOURCE_DIR;
const std::string kFixtures = kSourceDir + "/tests/data/lab/";

// Values copied as text from the raw files survive the double round trip exactly; scaled or
// derived ones (x100 for Fundao strains, Fundao volumetric strain printed to 10 significant
// digits) agree to a few ulps. 1e-9 relative covers both with margin.
constexpr double kCopiedValueTolerance = 1e-9;
// Hand-made curves: a handful of exactly representable operations; 1e-12 relative.
constexpr double kExactTolerance = 1e-12;

const LabTest& FindTest(const std::vector<LabTest>& tests, const std::string& test_id) {
  for (const LabTest& test : tests) {
    if (test.test_id == test_id) return test;
  }
  FAIL("no test " << test_id);
  return tests.front();
}

int CountDrainage(const std::vector<LabTest>& tests, Drainage drainage) {
  int count = 0;
  for (const LabTest& test : tests) count += test.drainage == drainage ? 1 : 0;
  return count;
}

// The curve of good.csv and the notes in good.json: 0 -> (0.2 %, 40 kPa) -> (1 %, 100 kPa) ->
// (2 %, 80 kPa).
LabTest HandMadeCurve() {
  LabTest test;
  test.test_id = "hand-made";
  test.axial_strain_pct = {0.0, 0.2, 1.0, 2.0};
  test.deviator_kPa = {0.0, 40.0, 100.0, 80.0};
  test.volumetric_strain_pct = {0.0, 0.1, 0.3, 0.2};
  return test;
}

}  // namespace

TEST_CASE("every shipped Fundao test loads: 9 drained and 4 undrained", "[calibrate][lab_data]") {
  const std::vector<LabTest> tests = LoadLabDataSet(kSourceDir + "/data/lab/fundao/index.json");
  REQUIRE(tests.size() == 13);
  CHECK(CountDrainage(tests, Drainage::kDrained) == 9);
  CHECK(CountDrainage(tests, Drainage::kUndrained) == 4);
  for (const LabTest& test : tests) {
    INFO(test.test_id);
    CHECK(test.data_set == "fundao");
    CHECK(test.void_ratio_initial.has_value());
    CHECK_FALSE(test.specific_gravity.has_value());  // unknown for the tailings
    CHECK(test.axial_strain_pct.front() == 0.0);
    if (test.drainage == Drainage::kDrained) {
      CHECK(test.volumetric_strain_pct.size() == test.axial_strain_pct.size());
      CHECK(test.void_ratio.size() == test.axial_strain_pct.size());
    } else {
      CHECK(test.excess_pore_pressure_kPa.size() == test.axial_strain_pct.size());
    }
  }

  // test_results.csv rows 2-32 (TX-01): peak q = 748.0478551 kPa at strain_axial = 0.2.
  const LabTest& tx01 = FindTest(tests, "TX-01");
  CHECK(tx01.axial_strain_pct.size() == 31);
  CHECK(tx01.confining_kPa == 300.0);
  CHECK(*tx01.void_ratio_initial == 0.808);
  const PeakDeviator peak = FindPeakDeviator(tx01);
  CHECK(peak.deviator_kPa == Approx(748.0478551).epsilon(kCopiedValueTolerance));
  CHECK(peak.axial_strain_pct == Approx(20.0).epsilon(kCopiedValueTolerance));
  // Row 3: strain_vol = -0.011979029 read as delta e: eps_v = 0.011979029 / 1.808 = 0.6626 %,
  // compression positive; the raw void ratio is kept beside it.
  CHECK(tx01.axial_strain_pct[1] == Approx(1.0).epsilon(kCopiedValueTolerance));
  CHECK(tx01.volumetric_strain_pct[1] ==
        Approx(100.0 * 0.011979029 / 1.808).epsilon(kCopiedValueTolerance));
  CHECK(tx01.void_ratio[1] == 0.796020971);
  // The other reading stays available: -100 (e - e0) = 1.1979029 %.
  CHECK(-100.0 * (tx01.void_ratio[1] - *tx01.void_ratio_initial) ==
        Approx(1.1979029).epsilon(kCopiedValueTolerance));

  // TX-02 liquefies: peak q = 65.09953297 kPa at strain_axial = 0.0025, u ends at 200.58 kPa.
  const LabTest& tx02 = FindTest(tests, "TX-02");
  CHECK(tx02.axial_strain_pct.size() == 105);
  CHECK(FindPeakDeviator(tx02).deviator_kPa == 65.09953297);
  CHECK(FindPeakDeviator(tx02).axial_strain_pct == Approx(0.25).epsilon(kCopiedValueTolerance));
  CHECK(tx02.excess_pore_pressure_kPa.back() == 200.5845759);
  CHECK(tx02.volumetric_strain_pct.empty());

  // TX-10 starts at p0' = 600.25 kPa (the value the source used for p = p0 + q/3), not 600.
  CHECK(FindTest(tests, "TX-10").confining_kPa == 600.25);
}

TEST_CASE("every shipped KFS test loads: 25 drained and 12 undrained", "[calibrate][lab_data]") {
  const std::vector<LabTest> tests = LoadLabDataSet(kSourceDir + "/data/lab/kfs/index.json");
  REQUIRE(tests.size() == 37);
  CHECK(CountDrainage(tests, Drainage::kDrained) == 25);
  CHECK(CountDrainage(tests, Drainage::kUndrained) == 12);
  for (const LabTest& test : tests) {
    INFO(test.test_id);
    CHECK(test.specific_gravity == 2.65);
    CHECK(test.void_ratio_initial.has_value() == (test.drainage == Drainage::kDrained));
    CHECK(test.mean_effective_kPa.size() == test.axial_strain_pct.size());
  }

  // TMD1.dat: 421 rows; max q = 128.0364708 kPa at eps1 = 26.64078594 %; row 2 copied verbatim.
  const LabTest& tmd1 = FindTest(tests, "TMD1");
  CHECK(tmd1.axial_strain_pct.size() == 421);
  CHECK(FindPeakDeviator(tmd1).deviator_kPa == 128.0364708);
  CHECK(FindPeakDeviator(tmd1).axial_strain_pct == 26.64078594);
  CHECK(tmd1.volumetric_strain_pct[1] == 0.026625257);
  CHECK(tmd1.void_ratio[1] == 0.995600184);
  CHECK(tmd1.confining_kPa == 50.58);  // p' - q/3 of row 1: 51.2893525 - 2.129275496 / 3

  // TMD10.dat has a one-line header: its first data row (p' = 401.29 kPa) must not be lost.
  const LabTest& tmd10 = FindTest(tests, "TMD10");
  CHECK(tmd10.axial_strain_pct.size() == 414);
  CHECK(tmd10.mean_effective_kPa.front() == 401.29);
  CHECK(*tmd10.void_ratio_initial == 0.846817961);

  // TMD17.dat line 444 is an axial strain spike (22.486 % between 22.336 % and 22.434 %): dropped.
  CHECK(FindTest(tests, "TMD17").axial_strain_pct.size() == 469 - 1);

  // TMU-MT1.dat: the absolute pore pressure 500.742 -> 501.186 kPa is an excess of 0.444 kPa.
  const LabTest& mt1 = FindTest(tests, "TMU-MT1");
  CHECK(mt1.axial_strain_pct.size() == 245);
  CHECK(mt1.excess_pore_pressure_kPa.front() == 0.0);
  CHECK(mt1.excess_pore_pressure_kPa[1] == Approx(0.444).epsilon(kCopiedValueTolerance));
  CHECK(FindPeakDeviator(mt1).deviator_kPa == 56.491);
  CHECK(mt1.confining_kPa == 104.297);  // sigma3' of row 1
  CHECK(mt1.volumetric_strain_pct.empty());

  // TMU-MT6.dat line 5 dips to eps1 = -0.0293 %: dropped, the next row follows row 1.
  const LabTest& mt6 = FindTest(tests, "TMU-MT6");
  CHECK(mt6.axial_strain_pct.size() == 404 - 1);
  CHECK(mt6.axial_strain_pct[1] == 0.0089);
}

TEST_CASE("the curve helpers work on every shipped test", "[calibrate][lab_data]") {
  for (const char* set : {"fundao", "kfs"}) {
    for (const LabTest& test :
         LoadLabDataSet(kSourceDir + "/data/lab/" + std::string(set) + "/index.json")) {
      INFO(test.test_id);
      const double e50 = SecantModulusE50MPa(test);
      const double initial = InitialTangentModulusMPa(test);
      CHECK(std::isfinite(e50));
      CHECK(e50 > 0.0);
      CHECK(std::isfinite(initial));
      CHECK(initial > 0.0);
      // Not every curve starts at exactly 0 % (TMD20 starts at -0.00036 %).
      const double start = test.axial_strain_pct.front();
      const LabTest resampled = InterpolateOnto(test, {start, 0.5, 1.0, 5.0, 10.0});
      CHECK(resampled.deviator_kPa.size() == 5);
      CHECK(resampled.deviator_kPa[0] == test.deviator_kPa[0]);
    }
  }
}

TEST_CASE("E50 of TX-01 matches a hand calculation", "[calibrate][lab_data]") {
  // q_peak / 2 = 374.02392755 kPa lies between rows (3 %, 337.5407426) and (4 %, 396.3062836):
  // eps_50 = 3 + 36.48318495 / 58.765541 = 3.620826 %, E50 = 374.0239 / 3.620826 kPa/% = 10.3298
  // MPa. The hand value carries 6 digits; 1e-5 relative.
  const LabTest tx01 = LoadLabTest(kSourceDir + "/data/lab/fundao/TX-01.json");
  CHECK(SecantModulusE50MPa(tx01) == Approx(10.32980).epsilon(1e-5));
}

TEST_CASE("the good fixture loads with its metadata", "[calibrate][lab_data]") {
  const std::vector<LabTest> tests = LoadLabDataSet(kFixtures + "index.json");
  REQUIRE(tests.size() == 1);
  const LabTest& test = tests.front();
  CHECK(test.test_id == "GOOD");
  CHECK(test.drainage == Drainage::kDrained);
  CHECK(test.confining_kPa == 100.0);
  CHECK(test.void_ratio_initial == 0.8);
  CHECK_FALSE(test.dry_density_g_cm3.has_value());
  CHECK_FALSE(test.specimen_preparation.has_value());
  CHECK(test.columns.size() == 3);
  CHECK(test.curve_path == kFixtures + "good.csv");
  CHECK(test.axial_strain_pct == std::vector<double>{0.0, 0.2, 1.0, 2.0});
  CHECK(test.deviator_kPa == std::vector<double>{0.0, 40.0, 100.0, 80.0});
  CHECK(test.excess_pore_pressure_kPa.empty());
}

TEST_CASE("bad lab files are rejected with file, line and reason", "[calibrate][lab_data]") {
  const auto load = [](const std::string& name) { return LoadLabTest(kFixtures + name); };
  using Catch::Contains;
  CHECK_THROWS_AS(load("missing_column.json"), ConfigError);
  CHECK_THROWS_WITH(load("missing_column.json"),
                    Contains("tests/data/lab/missing_column.csv:1: drained test needs column "
                             "'volumetric_strain_pct'"));
  CHECK_THROWS_WITH(load("nan.json"),
                    Contains("tests/data/lab/nan.csv:4: deviator_kPa = 'nan': not a finite "
                             "number"));
  CHECK_THROWS_WITH(load("non_monotone.json"),
                    Contains("tests/data/lab/non_monotone.csv:5: axial_strain_pct decreases "
                             "from 3.2 to 3.1"));
  CHECK_THROWS_WITH(load("empty_cell.json"),
                    Contains("tests/data/lab/empty_cell.csv:3: deviator_kPa is empty"));
  CHECK_THROWS_WITH(load("bad_number.json"),
                    Contains("tests/data/lab/bad_number.csv:3: deviator_kPa = '4O': not a "
                             "number"));
  CHECK_THROWS_WITH(load("unknown_column.json"),
                    Contains("tests/data/lab/unknown_column.csv:1: unknown column 'q_kPa'"));
  CHECK_THROWS_WITH(load("unknown_key.json"),
                    Contains("tests/data/lab/unknown_key.json:30: unknown key 'colour'"));
  CHECK_THROWS_WITH(load("wrong_drainage.json"),
                    Contains("tests/data/lab/wrong_drainage.json:7: drainage = \"partially\": "
                             "must be \"drained\" or \"undrained\""));
  CHECK_THROWS_WITH(load("duplicate_key.json"),
                    Contains("tests/data/lab/duplicate_key.json:15: key 'confining_kPa' appears "
                             "twice"));
  // A published data set's test must state its licence; a user's own may leave it out.
  CHECK_THROWS_WITH(LoadLabTest(kFixtures + "missing_key.json", LabMetadataKeys::kComplete),
                    Contains("tests/data/lab/missing_key.json: missing key 'licence'"));
  CHECK(load("missing_key.json").licence == kPrivateNotStated);
  CHECK_THROWS_WITH(load("minimal_no_confining.json"),
                    Contains("tests/data/lab/minimal_no_confining.json: missing key "
                             "'confining_kPa'"));
  CHECK_THROWS_WITH(load("negative_confining.json"),
                    Contains("tests/data/lab/negative_confining.json:14: confining_kPa = -100.0: "
                             "must be in [0.001, 1000000]"));
  CHECK_THROWS_WITH(load("no_such_test.json"),
                    Contains("tests/data/lab/no_such_test.json: cannot read the lab file"));
  CHECK_THROWS_WITH(LoadLabDataSet(kFixtures + "duplicate_test_index.json"),
                    Contains("duplicate_test_index.json: test_id 'GOOD' appears twice"));
}

TEST_CASE("a test with only the keys a calibration needs loads with the stated defaults",
          "[calibrate][lab_data]") {
  const LabTest test = LoadLabTest(kFixtures + "minimal.json");
  CHECK(test.test_id == "MINIMAL");
  CHECK(test.drainage == Drainage::kDrained);
  CHECK(test.confining_kPa == 100.0);
  CHECK(test.mean_effective_initial_kPa == 100.0);  // isotropic consolidation
  CHECK(test.data_set == kPrivateDataSet);
  CHECK(test.material == kNotStated);
  CHECK(test.test_type == "triaxial_compression");
  CHECK_FALSE(test.void_ratio_initial.has_value());
  CHECK_FALSE(test.specific_gravity.has_value());
  CHECK(test.density_note == kNotStated);
  for (const std::string* text :
       {&test.source, &test.source_file, &test.source_sha256, &test.licence, &test.attribution}) {
    CHECK(*text == kPrivateNotStated);
  }
  CHECK(test.notes.empty());
  CHECK(test.conversion.empty());
  // No "columns": the CSV's own columns, described as not stated.
  CHECK(test.columns == std::map<std::string, std::string>{{"axial_strain_pct", kNotStated},
                                                           {"deviator_kPa", kNotStated},
                                                           {"volumetric_strain_pct", kNotStated}});
  CHECK(test.deviator_kPa == std::vector<double>{0.0, 40.0, 100.0, 80.0});
  // A published data set requires every key.
  CHECK_THROWS_WITH(LoadLabTest(kFixtures + "minimal.json", LabMetadataKeys::kComplete),
                    Catch::Contains("minimal.json: missing key 'data_set'"));
}

TEST_CASE("E50, peak and initial tangent of a hand-made curve", "[calibrate][lab_data]") {
  const LabTest test = HandMadeCurve();
  const PeakDeviator peak = FindPeakDeviator(test);
  CHECK(peak.deviator_kPa == 100.0);
  CHECK(peak.axial_strain_pct == 1.0);
  CHECK(peak.index == 2);
  // q = 50 kPa on the segment (0.2 %, 40) -> (1 %, 100): eps_50 = 0.2 + 10/75 = 1/3 %;
  // E50 = 50 kPa / (1/3 %) = 150 kPa/% = 15 MPa.
  CHECK(SecantModulusE50MPa(test) == Approx(15.0).epsilon(kExactTolerance));
  // Chord over 0.1 %: q(0.1) = 20 kPa, 200 kPa/% = 20 MPa; over 0.5 %: q(0.5) = 62.5 kPa,
  // 125 kPa/% = 12.5 MPa.
  CHECK(InitialTangentModulusMPa(test) == Approx(20.0).epsilon(kExactTolerance));
  CHECK(InitialTangentModulusMPa(test, 0.5) == Approx(12.5).epsilon(kExactTolerance));
  CHECK_THROWS_WITH(InitialTangentModulusMPa(test, 0.0), Catch::Contains("must be > 0"));
  CHECK_THROWS_WITH(InitialTangentModulusMPa(test, 2.5), Catch::Contains("must be <= 2"));

  // The loaded fixture holds the same curve.
  const LabTest loaded = LoadLabTest(kFixtures + "good.json");
  CHECK(SecantModulusE50MPa(loaded) == Approx(15.0).epsilon(kExactTolerance));

  // The secant starts at (eps_0, 0): shifting the curve by 1 % strain leaves E50 unchanged; a
  // seating deviator in the first row does not move the origin.
  LabTest shifted = test;
  for (double& strain : shifted.axial_strain_pct) strain += 1.0;
  CHECK(SecantModulusE50MPa(shifted) == Approx(15.0).epsilon(kExactTolerance));
  LabTest seated = test;
  seated.deviator_kPa[0] = 20.0;  // first segment now 20 -> 40 kPa, the rest unchanged
  CHECK(SecantModulusE50MPa(seated) == Approx(15.0).epsilon(kExactTolerance));

  LabTest starts_high = test;
  starts_high.deviator_kPa[0] = 60.0;
  CHECK_THROWS_WITH(SecantModulusE50MPa(starts_high),
                    Catch::Contains("first row has q = 60 kPa, already half the peak 100 kPa"));
}

TEST_CASE("InterpolateOnto resamples every curve and refuses to extrapolate",
          "[calibrate][lab_data]") {
  const LabTest test = HandMadeCurve();
  const LabTest resampled = InterpolateOnto(test, {0.0, 0.1, 1.5, 2.0});
  CHECK(resampled.axial_strain_pct == std::vector<double>{0.0, 0.1, 1.5, 2.0});
  REQUIRE(resampled.deviator_kPa.size() == 4);
  CHECK(resampled.deviator_kPa[0] == 0.0);
  CHECK(resampled.deviator_kPa[1] == Approx(20.0).epsilon(kExactTolerance));
  CHECK(resampled.deviator_kPa[2] == Approx(90.0).epsilon(kExactTolerance));
  CHECK(resampled.deviator_kPa[3] == 80.0);
  CHECK(resampled.volumetric_strain_pct[1] == Approx(0.05).epsilon(kExactTolerance));
  CHECK(resampled.excess_pore_pressure_kPa.empty());  // absent curves stay absent

  CHECK_THROWS_WITH(InterpolateOnto(test, {0.5, 2.5}),
                    Catch::Contains("InterpolateOnto(hand-made): axial strain grid[1] = 2.5: "
                                    "must be in [0, 2]"));
  CHECK_THROWS_WITH(InterpolateOnto(test, {1.0, 0.5}), Catch::Contains("non-decreasing"));
  CHECK_THROWS_WITH(InterpolateOnto(test, {-0.1}), Catch::Contains("must be in [0, 2]"));

  // A repeated strain (stress relaxing at one strain): the first sample wins at that strain.
  const std::vector<double> x = {0.0, 1.0, 1.0, 2.0};
  const std::vector<double> y = {0.0, 10.0, 12.0, 14.0};
  const std::vector<double> at = InterpolateCurve(x, y, {0.5, 1.0, 1.5});
  CHECK(at == std::vector<double>{5.0, 10.0, 13.0});
}

}  // namespace triaxcal::calibrate
