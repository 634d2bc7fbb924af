// Tests of calibrate/batch and `triaxcal batch`: bad job lists are rejected naming the key; a
// batch goes on after a job that fails (bad input, a failed simulation), reports each job in
// batch_summary.csv, and a second invocation skips the finished jobs and reruns the others.
#include "calibrate/study/batch.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <filesystem>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "calibrate/output/build_info.h"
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

std::string ErrorOf(const std::string& text) {
  try {
    ParseBatchJobs(json::parse(text), "/jobs");
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "";
}

// batch_summary.csv as {name: row cells}; the test's messages hold no commas or quotes except
// in the last column, which is not split further.
std::vector<std::vector<std::string>> SummaryRows(const fs::path& path) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(ReadText(path));
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::size_t start = 0;
    for (int c = 0; c < 9; ++c) {
      const std::size_t comma = line.find(',', start);
      cells.push_back(line.substr(start, comma - start));
      start = comma + 1;
    }
    cells.push_back(line.substr(start));
    rows.push_back(cells);
  }
  return rows;
}

// A tiny sample (10 x 20 mm, ~140 spheres, fixed generation friction) to 1 % strain: ~0.1 s.
const char* const kTinyRun = R"({
  "sample": {"diameter_mm": 10, "height_mm": 20, "porosity": 0.45, "generation_friction": 0.3},
  "test": {"confining_kPa": 100, "axial_strain_end_pct": 1, "measurement_radius_mm": 4,
           "snapshot_strains_pct": []},
  "engine": {"threads": 1}})";

}  // namespace

TEST_CASE("batch job lists: bad keys and values are rejected naming the key",
          "[calibrate][batch]") {
  CHECK(ErrorOf(R"({"jobs": [{"kind": "run", "job": "a.json"}]})").empty());
  const std::vector<BatchJob> jobs = ParseBatchJobs(
      json::parse(R"({"jobs": [{"kind": "sweep", "job": "s/a.json", "name": "x", "threads": 2},
                               {"kind": "run", "job": "/abs/b.json"}]})"),
      "/jobs");
  REQUIRE(jobs.size() == 2);
  CHECK(jobs[0].job_path == "/jobs/s/a.json");
  CHECK(jobs[0].kind == BatchJobKind::kSweep);
  CHECK(jobs[0].threads == 2);
  CHECK(jobs[1].name == "b");
  CHECK(jobs[1].job_path == "/abs/b.json");
  CHECK(ErrorOf(R"({"job": []})") == "unknown key 'job' (allowed: jobs)");
  CHECK(ErrorOf(R"({"jobs": []})") ==
        "jobs = []: must be a list of 1 to 10000 {\"kind\", \"job\"} objects");
  CHECK(ErrorOf(R"({"jobs": [{"job": "a.json"}]})") ==
        "jobs[0].kind: required (\"run\", \"sweep\" or \"calibrate\")");
  CHECK(ErrorOf(R"({"jobs": [{"kind": "fit", "job": "a.json"}]})") ==
        "jobs[0].kind = \"fit\": must be \"run\", \"sweep\" or \"calibrate\"");
  CHECK(ErrorOf(R"({"jobs": [{"kind": "run"}]})") == "jobs[0].job: required (the job file's path)");
  CHECK(ErrorOf(R"({"jobs": [{"kind": "run", "job": "a.json", "out": "x"}]})") ==
        "unknown key 'jobs[0].out' (allowed: kind, job, name, threads)");
  CHECK(ErrorOf(R"({"jobs": [{"kind": "run", "job": "a.json"},
                             {"kind": "sweep", "job": "other/a.json"}]})") ==
        "jobs[1].name = \"a\": repeats the name of jobs[0] (give each job a distinct \"name\")");
  CHECK_THAT(
      ErrorOf(R"({"jobs": [{"kind": "run", "job": "a.json", "name": "../up"}]})"),
      Catch::StartsWith("jobs[0].name = \"../up\": must be a folder name of 1 to 100 letters, "));
  CHECK(ErrorOf(R"({"jobs": [{"kind": "run", "job": "a.json", "threads": 0}]})") ==
        "jobs[0].threads = 0: must be an integer in [1, 1024]");
}

TEST_CASE("triaxcal batch: a failed job is reported and the rest go on, a rerun resumes",
          "[calibrate][batch]") {
  TempDir dir("resume");
  dir.Write("tiny.json", kTinyRun);
  // One consolidation step cannot reach the servo tolerance: the run finishes with status
  // servo_did_not_converge (exit 1).
  dir.Write("servo.json", R"({
      "sample": {"diameter_mm": 10, "height_mm": 20, "generation_friction": 0.3},
      "test": {"confining_kPa": 100, "measurement_radius_mm": 4, "snapshot_strains_pct": []},
      "servo": {"max_consolidation_steps": 1}, "engine": {"threads": 1}})");
  dir.Write("sweep.json", std::string("{\"base\": ") + kTinyRun + R"(,
      "design": {"type": "grid"},
      "parameters": [{"key": "contact.friction", "values": [0.3, 0.6]}]})");
  const std::string list = dir.Write("jobs.json", R"({"jobs": [
      {"kind": "run", "job": "missing.json", "name": "first_missing"},
      {"kind": "run", "job": "tiny.json"},
      {"kind": "run", "job": "servo.json"},
      {"kind": "calibrate", "job": "no_calibration.json"},
      {"kind": "sweep", "job": "sweep.json", "threads": 1}]})");
  const fs::path out = dir.path() / "out";
  CHECK(RunTriaxcalToLog("batch " + list + " --out " + out.string(), dir.path() / "first.log") ==
        1);
  auto rows = SummaryRows(out / "batch_summary.csv");
  INFO(ReadText(dir.path() / "first.log"));
  REQUIRE(rows.size() == 5);
  CHECK(rows[0][1] == "first_missing");
  CHECK(rows[0][4] == "bad_input");
  CHECK_THAT(rows[0][9], Catch::Contains("cannot read the job file"));
  CHECK(rows[1][4] == "completed");
  CHECK(rows[2][4] == "runs_failed");
  CHECK_THAT(rows[2][9], Catch::Contains("servo_did_not_converge"));
  CHECK(rows[3][4] == "bad_input");  // its job file does not exist
  CHECK(rows[4][4] == "completed");
  for (const auto& row : rows) CHECK(row[7] == "false");
  CHECK(fs::is_regular_file(out / "tiny" / "summary.json"));
  CHECK(fs::is_regular_file(out / "sweep" / "table.csv"));
  // Each job's status records the build; a second batch reads it back (below) all the same.
  CHECK(json::parse(ReadText(out / "tiny.status.json"))[kBuildInfoKey] ==
        json::parse(BuildInfoJson().dump()));
  CHECK_THAT(ReadText(out / "first_missing.log"), Catch::Contains("cannot read the job file"));

  // The missing job appears; the second invocation runs it and the other unfinished one, and
  // skips the three that finished.
  dir.Write("missing.json", kTinyRun);
  CHECK(RunTriaxcalToLog("batch " + list + " --out " + out.string(), dir.path() / "second.log") ==
        1);
  rows = SummaryRows(out / "batch_summary.csv");
  REQUIRE(rows.size() == 5);
  CHECK(rows[0][4] == "completed");
  CHECK(rows[0][7] == "false");
  CHECK(rows[1][7] == "true");
  CHECK(rows[2][4] == "runs_failed");
  CHECK(rows[2][7] == "true");
  CHECK(rows[3][7] == "false");
  CHECK(rows[4][7] == "true");
  CHECK_THAT(ReadText(dir.path() / "second.log"),
             Catch::Contains("run tiny: completed in a previous batch, skipped"));

  // A changed job file runs again.
  dir.Write("tiny.json", std::string(kTinyRun) + "\n");
  CHECK(RunTriaxcalToLog("batch " + list + " --out " + out.string() + " --quiet",
                         dir.path() / "third.log") == 1);
  rows = SummaryRows(out / "batch_summary.csv");
  CHECK(rows[1][4] == "completed");
  CHECK(rows[1][7] == "false");
}

TEST_CASE("triaxcal batch: a SIGTERM to the batch alone reaches its job, which stops (exit 143)",
          "[calibrate][batch]") {
  TempDir dir("term");
  // A run sheared slowly to 15 % (tens of seconds): the signal lands while it runs.
  dir.Write("long.json", R"({
      "sample": {"diameter_mm": 10, "height_mm": 20, "porosity": 0.45, "generation_friction": 0.3},
      "test": {"confining_kPa": 100, "inertial_number": 1e-5, "measurement_radius_mm": 4,
               "snapshot_strains_pct": []},
      "engine": {"threads": 1}})");
  dir.Write("tiny.json", kTinyRun);
  const std::string list = dir.Write("jobs.json", R"({"jobs": [
      {"kind": "run", "job": "long.json"}, {"kind": "run", "job": "tiny.json"}]})");
  const fs::path out = dir.path() / "out";
  const pid_t child = StartTriaxcal({"batch", list, "--out", out.string()});
  REQUIRE(child >= 0);
  // Until the job has written resolved.json (its process is running), then a little more.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!fs::exists(out / "long" / "resolved.json") &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  kill(child, SIGTERM);  // the batch's process only, as a scheduler's kill would be
  int status = 0;
  waitpid(child, &status, 0);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 143);
  const auto rows = SummaryRows(out / "batch_summary.csv");
  REQUIRE(rows.size() == 2);
  CHECK(rows[0][4] == "stopped");
  CHECK(rows[0][5] == "143");
  CHECK(rows[1][4] == "not_started");
  const json summary = json::parse(ReadText(out / "long" / "summary.json"));
  CHECK(summary["status"] == "stopped");
  CHECK(summary["complete"] == false);
}

TEST_CASE("triaxcal batch: a resumed batch folder with a symbolic link inside exits 2",
          "[calibrate][batch]") {
  TempDir dir("batch_links");
  dir.Write("tiny.json", kTinyRun);
  const std::string list =
      dir.Write("batch.json", R"({"jobs": [{"kind": "run", "job": "tiny.json", "name": "r1"}]})");
  const fs::path out = dir.path() / "out";
  fs::create_directory(out);
  const std::string outside = dir.Write("outside.txt", "precious");
  fs::create_symlink(outside, out / "r1.log");
  const testing::Outcome o = testing::RunTriaxcal(dir, "batch " + list + " --out " + out.string());
  // Before: the job's log was appended to outside.txt.
  CHECK(o.exit_code == 2);
  CHECK_THAT(o.err, Catch::Contains((out / "r1.log").string() + " is a symbolic link"));
  CHECK(ReadText(outside) == "precious");
  CHECK_FALSE(fs::exists(out / "r1"));
}

}  // namespace triaxcal::calibrate
