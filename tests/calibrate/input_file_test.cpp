// Tests of calibrate/input_file and of hostile input through the commands: a directory, a FIFO,
// /dev/zero or a file past the size limit given as an input exits 2 naming the path, at once; a
// number beyond a double (1e999) exits 2 naming the file, line, column and key; a very long key
// or value is quoted cut in the message, with its length.
#include "calibrate/io/input_file.h"

#include <sys/stat.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>

#include "calibrate/job/config.h"
#include "calibrate/lab/lab_data.h"
#include "calibrate/study/sweep.h"
#include "kernel/core/error.h"
#include "tests/calibrate/test_support.h"

namespace triaxcal::calibrate {
namespace {

namespace fs = std::filesystem;
const std::string kSourceDir = TRIAXCAL_SOURCE_DIR;
using Catch::Contains;
using nlohmann::json;
using testing::ReadText;
using testing::RunTriaxcal;
using testing::TempDir;

std::string ReadError(const std::string& path) {
  try {
    ReadInputFile(path, "job file");
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "";
}

std::string ParseError(const std::string& text) {
  try {
    ParseRunConfig(ParseJobText(text));
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "";
}

// A message that quotes a cut text stays this short: the 200 quoted characters plus the rest of
// the sentence (key names, the allowed keys of a section).
constexpr std::size_t kShortMessage = 1000;

}  // namespace

TEST_CASE("input files: only a regular file within the size limit is read",
          "[calibrate][input_file]") {
  TempDir dir("kinds");
  const std::string good = dir.Write("good.json", "{}");
  CHECK(ReadInputFile(good, "job file") == "{}");
  CHECK_THAT(ReadError(dir.path().string()),
             Contains(dir.path().string() + ": not a regular file (a directory)"));
  CHECK_THAT(ReadError("/dev/zero"),
             Contains("/dev/zero: not a regular file (a character device)"));
  const std::string fifo = (dir.path() / "fifo").string();
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  // Opening a FIFO with no writer would block for ever; stat first means it is never opened.
  CHECK_THAT(ReadError(fifo), Contains(fifo + ": not a regular file (a FIFO)"));
  CHECK_THAT(ReadError((dir.path() / "none.json").string()),
             Contains("none.json: cannot read the job file: No such file or directory"));
  // A sparse file one byte past the limit: no disk space, no time.
  const std::string big = (dir.path() / "big.json").string();
  std::ofstream(big).close();
  REQUIRE(::truncate(big.c_str(), static_cast<off_t>(kMaxInputFileBytes + 1)) == 0);
  CHECK_THAT(ReadError(big), Contains(big + ": larger than 64 MiB (67108865 bytes)"));
  CHECK_NOTHROW(CheckInputFile(big, "packing file", kMaxPackingFileBytes));
}

TEST_CASE("long texts in messages are cut to 200 characters with their length",
          "[calibrate][input_file]") {
  CHECK(CutForMessage("short") == "short");
  const std::string exact(kMaxQuotedCharacters, 'a');
  CHECK(CutForMessage(exact) == exact);
  CHECK(CutForMessage(std::string(5'000'000, 'v')) ==
        std::string(kMaxQuotedCharacters, 'v') + "... (5000000 characters)");
  // A cut never splits a UTF-8 character: 199 ASCII bytes, then a 2-byte 'é'.
  const std::string accented = std::string(kMaxQuotedCharacters - 1, 'a') + "\xc3\xa9" + "tail";
  CHECK(CutForMessage(accented) ==
        std::string(kMaxQuotedCharacters - 1, 'a') + "... (205 characters)");

  const std::string long_key(1'000'000, 'k');
  const std::string unknown = ParseError(R"({"sample": {")" + long_key + R"(": 1}})");
  CHECK_THAT(unknown, Contains("unknown key 'sample." + std::string(kMaxQuotedCharacters - 7, 'k') +
                               "... (1000007 characters)'"));
  CHECK(unknown.size() < kShortMessage);
  const std::string long_value(5'000'000, 'x');
  const std::string value = ParseError(R"({"sample": {"method": ")" + long_value + R"("}})");
  CHECK_THAT(value, Contains("sample.method = \"xxx"));
  CHECK_THAT(value, Contains("... (5000002 characters)"));
  CHECK(value.size() < kShortMessage);
  const std::string duplicate = ParseError("{\"" + long_key + "\": 1, \"" + long_key + "\": 2}");
  CHECK_THAT(duplicate, Contains("... (1000000 characters)' appears twice"));
  CHECK(duplicate.size() < kShortMessage);
}

TEST_CASE("a number beyond a double is reported with its line, column and key",
          "[calibrate][input_file]") {
  CHECK(ParseError("{\"sample\": {\"diameter_mm\": 1e999}}") ==
        "line 1, column 28: number 1e999 is out of range of a double (at key "
        "'sample.diameter_mm')");
  CHECK(ParseError("{\n  \"test\": {\n    \"confining_kPa\": [100, -1e999]}}") ==
        "line 3, column 28: number -1e999 is out of range of a double (at key "
        "'test.confining_kPa[1]')");
  CHECK(ParseError("[{}, {\"a\": [1e400]}]") ==
        "line 1, column 13: number 1e400 is out of range of a double (at key '[1].a[0]')");
  // Other syntax errors keep the parser's reason, with the key where there is one.
  CHECK_THAT(ParseError("{\"sample\": {\"diameter_mm\": 1.}}"),
             Contains("invalid JSON: [json.exception.parse_error.101]"));
  CHECK_THAT(ParseError("{\"sample\": {\"diameter_mm\": 1.}}"),
             Contains("(at key 'sample.diameter_mm')"));
}

TEST_CASE("triaxcal: 1e999, a directory or a FIFO as input exits 2 naming the file",
          "[calibrate][input_file]") {
  TempDir dir("commands");
  const std::string job = dir.Write("job.json", "{\"sample\": {\"height_mm\": 1e999}}");
  const fs::path out = dir.path() / "out";
  testing::Outcome o = RunTriaxcal(dir, "run " + job + " --out " + out.string());
  CHECK(o.exit_code == 2);
  CHECK_THAT(o.err, Contains(job + ": line 1, column 26: number 1e999 is out of range of a double "
                                   "(at key 'sample.height_mm')"));
  CHECK_FALSE(fs::exists(out));

  o = RunTriaxcal(dir, "run " + dir.path().string() + " --out " + out.string());
  CHECK(o.exit_code == 2);
  CHECK_THAT(o.err, Contains("not a regular file (a directory)"));
  const std::string fifo = (dir.path() / "fifo.json").string();
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  const auto start = std::chrono::steady_clock::now();
  o = RunTriaxcal(dir, "run " + fifo + " --out " + out.string());
  CHECK(o.exit_code == 2);
  CHECK_THAT(o.err, Contains(fifo + ": not a regular file (a FIFO)"));
  CHECK(std::chrono::steady_clock::now() - start < std::chrono::seconds(10));
  CHECK_FALSE(fs::exists(out));

  // A sweep file, its base given as a path, and a batch list.
  const std::string sweep = dir.Write("sweep.json", R"({"base": "fifo.json", "design": {"type":
      "grid"}, "parameters": [{"key": "contact.friction", "values": [0.3, 1e999]}]})");
  o = RunTriaxcal(dir, "sweep " + sweep + " --out " + out.string());
  CHECK(o.exit_code == 2);
  CHECK_THAT(o.err, Contains(sweep + ": line 2, column 75: number 1e999 is out of range of a "
                                     "double (at key 'parameters[0].values[1]')"));
  dir.Write("sweep.json", R"({"base": "fifo.json", "design": {"type": "grid"},
      "parameters": [{"key": "contact.friction", "values": [0.3]}]})");
  o = RunTriaxcal(dir, "sweep " + sweep + " --out " + out.string());
  CHECK(o.exit_code == 2);
  CHECK_THAT(o.err, Contains("base = \"fifo.json\": " + fifo + ": not a regular file (a FIFO)"));
  o = RunTriaxcal(dir, "batch /dev/zero --out " + out.string());
  CHECK(o.exit_code == 2);
  CHECK_THAT(o.err, Contains("/dev/zero: not a regular file (a character device)"));
  CHECK_FALSE(fs::exists(out));
}

TEST_CASE("triaxcal predict: a FIFO as the calibration's resolved job exits 2 naming it",
          "[calibrate][input_file]") {
  // Before: predict opened it with std::ifstream and blocked for ever.
  TempDir dir("predict_fifo");
  fs::create_directory(dir.path() / "calibration");
  const std::string fifo = (dir.path() / "calibration" / "resolved.json").string();
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  const fs::path out = dir.path() / "out";
  const testing::Outcome o =
      RunTriaxcal(dir, "predict " + (dir.path() / "calibration").string() + " " + kSourceDir +
                           "/tests/data/lab/good.json --out " + out.string());
  CHECK(o.exit_code == 2);
  CHECK_THAT(o.err, Contains(fifo + ": not a regular file (a FIFO); the calibration's resolved "
                                    "job must be one"));
  CHECK_FALSE(fs::exists(out));
}

TEST_CASE("lab metadata: 1e999 and a curve file that is a directory are named",
          "[calibrate][input_file][lab_data]") {
  TempDir dir("lab");
  json metadata = json::parse(ReadText(fs::path(kSourceDir) / "tests/data/lab/good.json"));
  fs::copy_file(fs::path(kSourceDir) / "tests/data/lab/good.csv", dir.path() / "good.csv");
  std::string text = metadata.dump(2);
  const std::string number = "\"confining_kPa\": 100.0";
  REQUIRE(text.find(number) != std::string::npos);
  text.replace(text.find(number), number.size(), "\"confining_kPa\": 1e999");
  const std::string overflow = dir.Write("overflow.json", text);
  CHECK_THROWS_WITH(
      LoadLabTest(overflow),
      Contains(overflow + ": line ") && Contains("number 1e999 is out of range of a double (at key "
                                                 "'confining_kPa')"));
  fs::create_directory(dir.path() / "curve_dir");
  metadata["curve_file"] = "curve_dir";
  const std::string folder = dir.Write("folder.json", metadata.dump(2));
  CHECK_THROWS_WITH(LoadLabTest(folder), Contains("curve_dir: not a regular file (a directory)"));
}

TEST_CASE("a sample or a shear rate that cannot be run is refused before anything is allocated",
          "[calibrate][input_file]") {
  // The estimate is (1 - n) d^2 h / 4 / (4/3 E[r^3]); lengths are at most 1e4 mm (1e308 mm is
  // refused by that range first).
  CHECK_THAT(ParseError(R"({"sample": {"diameter_mm": 1e308}})"),
             Contains("sample.diameter_mm = 1e+308: must be in [0.001, 10000]"));
  CHECK_THAT(ParseError(R"({"sample": {"diameter_mm": 1000, "height_mm": 1000}})"),
             Contains("sample.diameter_mm = 1000, sample.height_mm = 1000: the sample would hold "
                      "about 7.35e+07 spheres of radius 0.85 to 1.41 mm at porosity 0.4; must be "
                      "at most 5000000 (a smaller sample or larger spheres)"));
  // A 39.1 x 80 mm sample of 9,000 spheres passes; 480 times its volume passes, 650 times not.
  CHECK(ParseError(R"({"sample": {"diameter_mm": 200, "height_mm": 1500}})").empty());
  CHECK_THAT(ParseError(R"({"sample": {"diameter_mm": 200, "height_mm": 2000}})"),
             Contains("must be at most 5000000"));
  CHECK_THAT(
      ParseError(R"({"test": {"axial_strain_rate_per_s": 1e-300}})"),
      Contains("test.axial_strain_rate_per_s = 1e-300: shearing to 15 % would take about 1.39e+304 "
               "steps of at most "));
  CHECK_THAT(ParseError(R"({"test": {"axial_strain_rate_per_s": 1e-300}})"),
             Contains("must be at most 1e+10 (a faster rate)"));
  // A rate from the inertial number at the lowest confining stress and inertial number.
  CHECK_THAT(ParseError(R"({"test": {"confining_kPa": 0.001, "inertial_number": 1e-7}})"),
             Contains("test.inertial_number = 1e-07 (8.52e-07 /s at 0.001 kPa): shearing to 15 % "
                      "would take about 1.64e+10 steps"));
  // Under a calibration's "simulation" the keys carry the prefix.
  try {
    ParseRunConfig(json::parse(R"({"sample": {"diameter_mm": 1000, "height_mm": 1000}})"),
                   "simulation");
    FAIL("no error");
  } catch (const ConfigError& error) {
    CHECK_THAT(error.what(), Catch::StartsWith("simulation.sample.diameter_mm = 1000"));
  }
}

}  // namespace triaxcal::calibrate
