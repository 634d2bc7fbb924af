// Tests of `triaxcal run` through the real executable: bad input exits 2 and writes nothing, a
// tiny job writes its outputs with no temporary file left, a physical failure exits 1, and
// Ctrl-C, SIGTERM or SIGHUP stops the run with its outputs marked incomplete (exit 130, 143, 129).
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "calibrate/job/config.h"
#include "tests/calibrate/test_support.h"

namespace triaxcal::calibrate {
namespace {

namespace fs = std::filesystem;
using testing::Outcome;
using testing::ReadText;
using testing::StartTriaxcal;
using testing::RunTriaxcal;
using testing::TempDir;

// A tiny sample (10 x 20 mm, ~150 spheres) at two pressures to 1 % strain: well under a second.
const char* const kTinyJob = R"({
  "sample": {"diameter_mm": 10, "height_mm": 20, "porosity": 0.45, "generation_friction": 0.3},
  "test": {"confining_kPa": [100, 200], "axial_strain_end_pct": 1, "measurement_radius_mm": 4},
  "engine": {"threads": 1}})";

// The same sample sheared slowly to 15 %: tens of seconds, so a Ctrl-C lands mid-shear.
const char* const kLongJob = R"({
  "sample": {"diameter_mm": 10, "height_mm": 20, "porosity": 0.45, "generation_friction": 0.3},
  "test": {"confining_kPa": [100, 200], "inertial_number": 1e-5, "measurement_radius_mm": 4},
  "engine": {"threads": 1}})";

int CountTemporaries(const fs::path& root) {
  int count = 0;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    count += entry.path().extension() == ".tmp" ? 1 : 0;
  }
  return count;
}

}  // namespace

TEST_CASE("triaxcal run: a bad job file exits 2 with the message and writes nothing",
          "[calibrate][run_command]") {
  TempDir dir("bad");
  const std::string out = (dir.path() / "out").string();
  struct Case {
    const char* job;
    const char* message;
  };
  const Case cases[] = {
      {R"({"sample": {"porosity": 0.95}})", "sample.porosity = 0.95: must be in [0.2, 0.9]"},
      {R"({"contact": {"knn": 1}})", "unknown key 'contact.knn' (allowed: friction, "},
      {R"({"test": {"confining_kPa": [100, -5]}})",
       "test.confining_kPa[1] = -5: must be in [0.001, 1000000]"},
      {R"({"sample": {"generation_friction": "fast"}})",
       "sample.generation_friction = \"fast\": must be a number >= 0 or \"auto\""},
      {R"({"sample": {"seed": 1}, })", "invalid JSON"},
      // A step above sqrt(m / kn) of the lightest sphere is refused with the job's key ...
      {R"({"sample": {"diameter_mm": 10, "height_mm": 20, "generation_friction": 0.3},
           "test": {"measurement_radius_mm": 4}, "engine": {"time_step_s": 1e-3}})",
       "engine.time_step_s = 0.001: must be <= 1.075917447e-05 s, sqrt(m / kn) of the lightest "
       "sphere"},
      // ... and only the kernel can check a shorter one against the generated sample's critical
      // step (1 / omega, rotation counted).
      {R"({"sample": {"diameter_mm": 10, "height_mm": 20, "generation_friction": 0.3},
           "test": {"measurement_radius_mm": 4}, "engine": {"time_step_s": 1e-5}})",
       "engine.time_step = 1e-05 s: must be in (0, "},
  };
  for (const Case& c : cases) {
    INFO(c.job);
    const std::string job = dir.Write("job.json", c.job);
    const Outcome o = RunTriaxcal(dir, "run " + job + " --out " + out);
    CHECK(o.exit_code == 2);
    CHECK_THAT(o.err, Catch::StartsWith("triaxcal run: " + job + ": "));
    CHECK_THAT(o.err, Catch::Contains(c.message));
    CHECK_FALSE(fs::exists(out));
  }
}

TEST_CASE("triaxcal run: bad arguments and a used --out exit 2 and write nothing",
          "[calibrate][run_command]") {
  TempDir dir("args");
  const std::string job = dir.Write("job.json", kTinyJob);
  const std::string out = (dir.path() / "out").string();
  CHECK(RunTriaxcal(dir, "run " + job).exit_code == 2);
  CHECK_THAT(RunTriaxcal(dir, "run --out " + out).err,
             Catch::Contains("run: job-file is required"));
  CHECK(RunTriaxcal(dir, "run " + job + " --out " + out + " --fast").exit_code == 2);
  CHECK(RunTriaxcal(dir, "run " + job + " --out " + out + " --threads 0").exit_code == 2);
  const Outcome missing =
      RunTriaxcal(dir, "run " + (dir.path() / "none.json").string() + " --out " + out);
  CHECK(missing.exit_code == 2);
  CHECK_THAT(missing.err, Catch::Contains("cannot read the job file"));
  CHECK_FALSE(fs::exists(out));

  fs::create_directories(out);
  std::ofstream(fs::path(out) / "notes.txt") << "mine";
  const Outcome used = RunTriaxcal(dir, "run " + job + " --out " + out);
  CHECK(used.exit_code == 2);
  CHECK_THAT(used.err, Catch::Contains("directory is not empty"));
  CHECK(ReadText(fs::path(out) / "notes.txt") == "mine");
  CHECK(std::distance(fs::directory_iterator(out), fs::directory_iterator()) == 1);
}

TEST_CASE("triaxcal run: a tiny two-pressure job writes every output and no temporary file",
          "[calibrate][run_command]") {
  TempDir dir("tiny");
  const std::string job = dir.Write("job.json", kTinyJob);
  const fs::path out = dir.path() / "out";
  const Outcome o = RunTriaxcal(dir, "run " + job + " --out " + out.string());
  INFO(o.err);
  REQUIRE(o.exit_code == 0);
  // Not a terminal: plain progress lines (at least the first report of each run,
  // calibrate/commands/run_progress.h), no \r. The tiny sample's 4 mm sphere reaches into the wall
  // layer, which each run says once, and nothing else is written to stderr.
  CHECK(o.err.find('\r') == std::string::npos);
  std::istringstream err_lines(o.err);
  int warnings = 0;
  bool first_reported = false, second_reported = false;
  for (std::string line; std::getline(err_lines, line);) {
    if (line.rfind("triaxcal run: [", 0) == 0) {
      first_reported |= line.find("] [1/2 100 kPa] preparing the sample (") != std::string::npos;
      second_reported |= line.find("] [2/2 200 kPa] preparing the sample (") != std::string::npos;
      continue;
    }
    CHECK_THAT(line, Catch::StartsWith("triaxcal run: warning (") &&
                         Catch::Contains("the measurement sphere (radius 4 mm) comes within"));
    ++warnings;
  }
  CHECK(warnings == 2);
  CHECK(first_reported);
  CHECK(second_reported);
  CHECK_THAT(o.out, Catch::Contains("Mohr-Coulomb of the peaks"));
  for (const char* file : {"resolved.json", "peaks.csv", "mohr_coulomb.json",
                           "confining_100kPa/curve.csv", "confining_100kPa/summary.json",
                           "confining_200kPa/curve.csv", "confining_200kPa/summary.json"}) {
    INFO(file);
    CHECK(fs::is_regular_file(out / file));
  }
  CHECK(CountTemporaries(out) == 0);
  // resolved.json is the job with its defaults: parsing it gives the same resolved job.
  const nlohmann::json resolved = nlohmann::json::parse(ReadText(out / "resolved.json"));
  CHECK(ResolvedJson(ParseRunConfig(resolved)) == resolved);
  CHECK(resolved == ResolvedJson(LoadRunConfig(job)));
  const nlohmann::json summary =
      nlohmann::json::parse(ReadText(out / "confining_200kPa/summary.json"));
  CHECK(summary["status"] == "completed");
  CHECK(summary["confining_kPa"].get<double>() == 200.0);
  CHECK(summary["peak_deviator_kPa"].get<double>() > 0.0);
  CHECK(nlohmann::json::parse(ReadText(out / "mohr_coulomb.json"))["points"].size() == 2);
}

TEST_CASE("triaxcal run: a physical failure exits 1 with the kernel's message",
          "[calibrate][run_command]") {
  TempDir dir("fail");
  // One consolidation step cannot reach the servo tolerance: status servo_did_not_converge.
  const std::string job = dir.Write("job.json", R"({
      "sample": {"diameter_mm": 10, "height_mm": 20},
      "test": {"confining_kPa": 100, "measurement_radius_mm": 4},
      "servo": {"max_consolidation_steps": 1}, "engine": {"threads": 1}})");
  const fs::path out = dir.path() / "out";
  const Outcome o = RunTriaxcal(dir, "run " + job + " --out " + out.string() + " --quiet");
  CHECK(o.exit_code == 1);
  CHECK_THAT(o.err, Catch::Contains("run at 100 kPa failed (servo_did_not_converge)"));
  CHECK(o.out.empty());  // --quiet
  const nlohmann::json summary = nlohmann::json::parse(ReadText(out / "summary.json"));
  CHECK(summary["status"] == "servo_did_not_converge");
  CHECK(summary["complete"] == false);
}

TEST_CASE(
    "triaxcal run: Ctrl-C, SIGTERM or SIGHUP stops the run, keeps its outputs marked "
    "incomplete, exits 128 + the signal",
    "[calibrate][run_command]") {
  // SIGTERM and SIGHUP take the path of Ctrl-C (calibrate/commands/interrupt.h).
  const auto [signal_number, exit_code] = GENERATE(table<int, int>(
      {std::make_tuple(SIGINT, 130), std::make_tuple(SIGTERM, 143), std::make_tuple(SIGHUP, 129)}));
  INFO("signal " << signal_number);
  TempDir dir("interrupt");
  const std::string job = dir.Write("job.json", kLongJob);
  const fs::path out = dir.path() / "out";
  const std::string err = (dir.path() / "stderr.txt").string();
  // stdout and stderr to files: no terminal, no progress line.
  const pid_t child = StartTriaxcal({"run", job, "--out", out.string()}, err);
  REQUIRE(child >= 0);
  // Wait until shearing has written resolved.json and a little more, then send the signal.
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  kill(child, signal_number);
  int status = 0;
  // The observer is asked every 250 steps; a few seconds is ample. Kill it if it hangs.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (waitpid(child, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      kill(child, SIGKILL);
      waitpid(child, &status, 0);
      FAIL("triaxcal run did not stop within 30 s of the signal");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  INFO(ReadText(err));
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == exit_code);
  CHECK_THAT(ReadText(err), Catch::Contains("stopped on request"));
  CHECK(CountTemporaries(out) == 0);
  const nlohmann::json summary =
      nlohmann::json::parse(ReadText(out / "confining_100kPa" / "summary.json"));
  CHECK(summary["status"] == "stopped");
  CHECK(summary["complete"] == false);
  CHECK(fs::is_regular_file(out / "confining_100kPa" / "curve.csv"));
  CHECK_FALSE(fs::exists(out / "confining_200kPa"));  // the next pressure never started
  const nlohmann::json fit = nlohmann::json::parse(ReadText(out / "mohr_coulomb.json"));
  CHECK(fit["complete"] == false);
}

TEST_CASE("triaxcal run: a second signal kills at once", "[calibrate][run_command]") {
  TempDir dir("second_signal");
  const std::string job = dir.Write("job.json", kLongJob);
  const fs::path out = dir.path() / "out";
  const pid_t child = StartTriaxcal({"run", job, "--out", out.string()});
  REQUIRE(child >= 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  // A SIGTERM, then a SIGHUP long before the run's next check: the second one kills by its own
  // signal, as the default action would. Both may be pending at once, and the kernel then hands
  // over the lower-numbered first, so either can be the second.
  kill(child, SIGTERM);
  kill(child, SIGHUP);
  int status = 0;
  waitpid(child, &status, 0);
  REQUIRE(WIFSIGNALED(status));
  CHECK((WTERMSIG(status) == SIGHUP || WTERMSIG(status) == SIGTERM));
}

TEST_CASE("triaxcal run: of runs started together on one --out exactly one runs",
          "[calibrate][run_command]") {
  TempDir dir("claim");
  const std::string job = dir.Write("job.json", kTinyJob);
  const std::string out = (dir.path() / "out").string();
  // Before: the empty-folder check and the first write were two steps, and a few of 40 such
  // starts failed with exit 1 on a rename race; now one claims the folder, the others exit 2.
  std::vector<pid_t> children;
  for (int i = 0; i < 8; ++i) {
    children.push_back(StartTriaxcal({"run", job, "--out", out, "--quiet"}));
  }
  int completed = 0, refused = 0;
  for (const pid_t child : children) {
    int status = 0;
    REQUIRE(::waitpid(child, &status, 0) == child);
    REQUIRE(WIFEXITED(status));
    completed += WEXITSTATUS(status) == 0 ? 1 : 0;
    refused += WEXITSTATUS(status) == 2 ? 1 : 0;
  }
  CHECK(completed == 1);
  CHECK(refused == 7);
  CHECK(CountTemporaries(out) == 0);
  CHECK(fs::exists(fs::path(out) / "confining_200kPa" / "summary.json"));
}

}  // namespace triaxcal::calibrate
