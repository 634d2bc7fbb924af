// Tests of the triaxcal command line (CLI11, calibrate/main.cpp and calibrate/commands/), through
// the real executable: every subcommand answers --help (and `triaxcal help <command>`) with each
// of its options described and an example, exit 0, without running anything; --version prints
// the project's version and the build; options take "--name value" and "--name=value"; a bad
// argument exits 2 with a message naming the subcommand and the argument; and the outputs
// record the build that wrote them.
#include <catch2/catch.hpp>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "calibrate/output/build_info.h"
#include "tests/calibrate/test_support.h"

namespace triaxcal::calibrate {
namespace {

namespace fs = std::filesystem;
using testing::Outcome;
using testing::ReadText;
using testing::RunTriaxcal;
using testing::TempDir;

// Every subcommand and the options (and positionals) its help must list.
const std::map<std::string, std::vector<std::string>> kOptions = {
    {"run", {"job-file", "--out", "--threads", "--quiet"}},
    {"sweep", {"sweep-file", "--out", "--workers", "--threads", "--quiet"}},
    {"calibrate", {"job-file", "--out", "--threads", "--quiet"}},
    {"predict", {"calibration-dir", "lab-files", "--out", "--density", "--threads", "--quiet"}},
    {"import-lab",
     {"csv-file",
      "--out",
      "--test-id",
      "--drainage",
      "--confining-kPa",
      "--map",
      "--strain-unit",
      "--stress-unit",
      "--volumetric-strain-positive",
      "--delimiter",
      "--skip-lines",
      "--void-ratio",
      "--relative-density-pct",
      "--dry-density-g-cm3",
      "--specific-gravity",
      "--mean-effective-initial-kPa",
      "--material",
      "--specimen-preparation",
      "--data-set",
      "--source",
      "--licence",
      "--attribution",
      "--note",
      "--replace"}},
    {"batch", {"job-list", "--out", "--quiet"}},
    {"bench",
     {"--threads", "--steps", "--seed", "--bonds", "--model", "--rolling-friction",
      "--reference-loop", "--json"}},
};

// The description the help gives `option`: the text after its name and value type on its line
// (CLI11 puts it on the next line, indented, when the name is long). "" when there is none.
std::string DescriptionOf(const std::string& help, const std::string& option) {
  std::istringstream lines(help);
  std::string line;
  while (std::getline(lines, line)) {
    const std::size_t start = line.find_first_not_of(' ');
    if (start != 2 || line.compare(2, option.size() + 1, option + " ") != 0) continue;
    // The name and its type ("--threads N", "job-file FILE REQUIRED"), then two or more spaces.
    const std::size_t gap = line.find("  ", 2);
    if (gap != std::string::npos) {
      const std::size_t text = line.find_first_not_of(' ', gap);
      if (text != std::string::npos) return line.substr(text);
    }
    std::string next;
    std::getline(lines, next);
    const std::size_t text = next.find_first_not_of(' ');
    return text == std::string::npos || text < 10 ? std::string() : next.substr(text);
  }
  return std::string();
}

TEST_CASE("triaxcal: every subcommand's --help describes each option and shows an example",
          "[calibrate][command_line]") {
  TempDir dir("help");
  const Outcome overall = RunTriaxcal(dir, "--help");
  CHECK(overall.exit_code == 0);
  for (const auto& [command, options] : kOptions) {
    INFO(command);
    // Even beside other arguments, and with a job that does not exist: nothing runs.
    const Outcome o = RunTriaxcal(dir, command + " no_such_job.json --help");
    CHECK(o.exit_code == 0);
    CHECK(o.err.empty());
    CHECK_THAT(o.out, Catch::Contains("Usage: triaxcal " + command + " [OPTIONS]"));
    for (const std::string& option : options) {
      INFO(option);
      CHECK(DescriptionOf(o.out, option).size() >= 8);
    }
    CHECK_THAT(o.out, Catch::Contains("example:\n  triaxcal " + command + " "));
    // `help <command>` is the same text.
    const Outcome again = RunTriaxcal(dir, "help " + command);
    CHECK(again.exit_code == 0);
    CHECK(again.out == o.out);
    // The overall help lists the command with its one-line description.
    CHECK_THAT(overall.out, Catch::Contains("  " + command + " "));
  }
  // Help is answered before the job's checks, even where a required argument is missing.
  CHECK(RunTriaxcal(dir, "calibrate --help").exit_code == 0);
  CHECK(RunTriaxcal(dir, "help").out == overall.out);

  Outcome o = RunTriaxcal(dir, "help nonsense");
  CHECK(o.exit_code == 2);
  CHECK(o.err.find("triaxcal help: unknown command 'nonsense'") == 0);
  o = RunTriaxcal(dir, "nonsense --out x");
  CHECK(o.exit_code == 2);
  CHECK(o.err.find("triaxcal: unknown command 'nonsense'") == 0);
  // No command: the overall help on stderr, exit 2.
  o = RunTriaxcal(dir, "");
  CHECK(o.exit_code == 2);
  CHECK(o.err == overall.out);
}

TEST_CASE("triaxcal --version: the project's version, then the build",
          "[calibrate][command_line]") {
  TempDir dir("version");
  const Outcome o = RunTriaxcal(dir, "--version");
  CHECK(o.exit_code == 0);
  CHECK(o.out ==
        std::string("triaxcal ") + TRIAXCAL_TEST_VERSION + "\nbuild: " + BuildInfoLine() + "\n");
  CHECK_THAT(BuildInfoLine(), Catch::Contains(CurrentBuild().simd_path));
  CHECK(RunTriaxcal(dir, "version").out == o.out);
}

TEST_CASE("triaxcal: bad arguments exit 2 naming the subcommand and the argument",
          "[calibrate][command_line]") {
  TempDir dir("bad_arguments");
  // Refused by the job parser, should a command line pass that must not: nothing runs.
  const std::string job = dir.Write("job.json", R"({"not_a_key": 1})");
  const std::string out = (dir.path() / "out").string();
  const std::string range = "must be an integer in [1, 1024], not ";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"run " + job + " --out " + out + " --fast", "triaxcal run: unknown argument '--fast'"},
      {"sweep " + job + " --out=" + out + " --colour red",
       "triaxcal sweep: unknown argument '--colour'"},
      {"calibrate " + job + " --out " + out + " --threads=0",
       "triaxcal calibrate: --threads: " + range + "'0'"},
      {"calibrate " + job + " --out " + out + " --threads 1025",
       "triaxcal calibrate: --threads: " + range + "'1025'"},
      {"run " + job + " --out " + out + " --threads two",
       "triaxcal run: --threads: " + range + "'two'"},
      {"sweep " + job + " --out " + out + " --workers 0",
       "triaxcal sweep: --workers: " + range + "'0'"},
      {"batch " + job + " --out " + out + " --threads 2",
       "triaxcal batch: unknown argument '--threads'"},
      {"bench --steps 0",
       "triaxcal bench: --steps: must be an integer in [1, 1000000000], not '0'"},
      {"bench --rolling-friction x", "triaxcal bench: Could not convert: --rolling-friction = x"},
      {"predict " + out + " --out " + out, "triaxcal predict: lab-files is required"},
      {"import-lab " + job + " --skip-lines -1",
       "triaxcal import-lab: --skip-lines: must be an integer in [0, 100000], not '-1'"},
      {"run " + job, "triaxcal run: --out is required"},
      {"run " + job + " --out=", "triaxcal run: --out: 1 required DIR missing"},
      {"run " + job + " --out ''", "triaxcal run: --out: needs a folder"},
      {"run --out " + out, "triaxcal run: job-file is required"},
      {"run " + job + " " + job + " --out " + out,
       "triaxcal run: unexpected argument '" + job + "'"},
      {"--bogus", "triaxcal: unknown argument '--bogus'"},
  };
  for (const auto& [args, message] : cases) {
    INFO(args);
    const Outcome o = RunTriaxcal(dir, args);
    CHECK(o.exit_code == 2);
    CHECK(o.err.find(message) == 0);
    CHECK_THAT(o.err, Catch::Contains("--help: the options)\n"));
    CHECK(o.out.empty());
    CHECK_FALSE(fs::exists(out));
  }
}

// A tiny run (~140 spheres to 1 %, well under a second) written with "--out=DIR": the options'
// "=" form is accepted, and summary.json records the build (calibrate/output/build_info.h).
TEST_CASE("triaxcal run: --out=DIR accepted and summary.json records the build",
          "[calibrate][command_line]") {
  TempDir dir("out_equals");
  const std::string job = dir.Write("job.json", R"({
    "sample": {"diameter_mm": 10, "height_mm": 20, "porosity": 0.45, "generation_friction": 0.3},
    "test": {"confining_kPa": 100, "axial_strain_end_pct": 1, "measurement_radius_mm": 4},
    "engine": {"threads": 1}})");
  const fs::path out = dir.path() / "out";
  const Outcome o =
      RunTriaxcal(dir, "run " + job + " --out=" + out.string() + " --threads=1 --quiet");
  REQUIRE(o.exit_code == 0);
  const nlohmann::json summary = nlohmann::json::parse(ReadText(out / "summary.json"));
  const nlohmann::json& build = summary.at(kBuildInfoKey);
  CHECK(build.at("version") == TRIAXCAL_TEST_VERSION);
  CHECK(build.at("simd_path") == CurrentBuild().simd_path);
  CHECK(build.at("compiler") == CurrentBuild().compiler);
  CHECK(build.at("build_type") == CurrentBuild().build_type);
  CHECK(build.at("march_native") == CurrentBuild().march_native);
  CHECK_FALSE(build.at("compiler").get<std::string>().empty());
}

}  // namespace
}  // namespace triaxcal::calibrate
