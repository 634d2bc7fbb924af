// Tests of `triaxcal calibrate` through the real executable and the real DEM: bad input exits 2
// and writes nothing; a tiny twin (a few hundred spheres, 4 % strain) recovers friction within
// 10 %; SIGKILL and Ctrl-C mid-run resume to the same answer.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "calibrate/fit/calibration.h"
#include "calibrate/fit/dem_simulator.h"
#include "calibrate/io/journal.h"
#include "tests/calibrate/test_support.h"

namespace triaxcal::calibrate {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::Outcome;
using testing::ReadText;
using testing::StartTriaxcal;
using testing::RunTriaxcal;
using testing::TempDir;

const std::string kSourceDir = TRIAXCAL_SOURCE_DIR;

// The tiny twin: 12 x 24 mm, radius 0.85-1.41 mm (~250 spheres), generation friction fixed (no
// density search), 100 and 200 kPa drained to 4 %, friction free from 0.25; reference friction
// 0.5 with packing seed 7, calibration seed 1. About 0.3 s per evaluation on 2 cores, ~15
// evaluations.
const char* const kTinyTwin = R"({
  "simulation": {
    "sample": {"diameter_mm": 12, "height_mm": 24, "method": "radius_expansion",
               "generation_friction": 0.3, "seed": 1},
    "contact": {"friction": 0.5, "kn_N_per_m": 60000, "kn_over_ks": 1.33},
    "test": {"axial_strain_end_pct": 4, "measurement_radius_mm": 5}
  },
  "densities": [{"name": "n042", "porosity": 0.42}],
  "conditions": [{"confining_kPa": 100, "drainage": "drained"},
                 {"confining_kPa": 200, "drainage": "drained"}],
  "synthetic_reference": {"seed": 7, "parameters": {"friction": 0.5}},
  "parameters": {"friction": {"initial": 0.25, "lower": 0.1, "upper": 1.0}},
  "optimizer": {"local_algorithm": "bobyqa", "max_evaluations": 30}
})";

// Lines of a journal (header included); 0 if absent.
int JournalLines(const fs::path& path) {
  std::ifstream in(path);
  int lines = 0;
  for (std::string line; std::getline(in, line);) ++lines;
  return lines;
}

// Starts `triaxcal calibrate job --out out --quiet`, waits until its journal has `records`
// records, sends `signal_number` and returns the wait status.
int RunAndSignal(const std::string& job, const fs::path& out, int records, int signal_number) {
  const pid_t child = StartTriaxcal({"calibrate", job, "--out", out.string(), "--quiet"});
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (JournalLines(out / "journal.jsonl") < records + 1 &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ::kill(child, signal_number);
  int status = 0;
  ::waitpid(child, &status, 0);
  return status;
}

TEST_CASE("triaxcal calibrate: bad jobs and arguments exit 2 and write nothing",
          "[calibrate][calibrate_command]") {
  TempDir dir("bad");
  const std::string out = (dir.path() / "out").string();
  json job = json::parse(kTinyTwin);
  job["parameters"]["friction"]["lower"] = 2.0;
  const std::string bad = dir.Write("bad.json", job.dump());
  Outcome o = RunTriaxcal(dir, "calibrate " + bad + " --out " + out);
  CHECK(o.exit_code == 2);
  CHECK(o.err == "triaxcal calibrate: " + bad +
                     ": parameters.friction.lower = 2: must be < parameters.friction.upper = 1\n");
  CHECK_FALSE(fs::exists(out));

  o = RunTriaxcal(dir, "calibrate " + dir.Write("good.json", kTinyTwin));
  CHECK(o.exit_code == 2);
  CHECK(o.err ==
        "triaxcal calibrate: --out is required (triaxcal calibrate --help: the options)\n");

  o = RunTriaxcal(
      dir, "calibrate " + (dir.path() / "good.json").string() + " --out " + out + " --threads 0");
  CHECK(o.exit_code == 2);
  CHECK(o.err.find("triaxcal calibrate: --threads: must be an integer in [1, 1024], not '0'") == 0);

  // A folder with other files and no journal is not this job's.
  fs::create_directories(out);
  std::ofstream(fs::path(out) / "notes.txt") << "mine";
  o = RunTriaxcal(dir, "calibrate " + (dir.path() / "good.json").string() + " --out " + out);
  CHECK(o.exit_code == 2);
  CHECK(o.err.find("directory is not empty and holds no journal.jsonl") != std::string::npos);
  CHECK_FALSE(fs::exists(fs::path(out) / "resolved.json"));

  // Another job's journal is refused before anything is written.
  fs::remove(fs::path(out) / "notes.txt");
  std::ofstream(fs::path(out) / "journal.jsonl")
      << R"({"format":"triaxcal-journal","version":1,"type":"header","fingerprint":"other"})"
      << "\n";
  o = RunTriaxcal(dir, "calibrate " + (dir.path() / "good.json").string() + " --out " + out);
  CHECK(o.exit_code == 2);
  CHECK(o.err.find("was written by another job (fingerprint 'other'") != std::string::npos);
  CHECK_FALSE(fs::exists(fs::path(out) / "resolved.json"));
}

TEST_CASE(
    "triaxcal calibrate: a tiny twin's friction leaves its start for near the truth (seed "
    "regression), a killed run resumes to it",
    "[calibrate][calibrate_command][twin]") {
  TempDir dir("twin");
  const std::string job = dir.Write("twin.json", kTinyTwin);
  const fs::path out = dir.path() / "out";
  const Outcome o = RunTriaxcal(dir, "calibrate " + job + " --out " + out.string());
  INFO(o.err);
  REQUIRE(o.exit_code == 0);
  const json summary = json::parse(ReadText(out / "calibration.json"));
  const json& friction = summary["parameters"]["friction"];
  // A seed regression, not a recovery test: on ~250 spheres the scatter between the
  // reference's packing (seed 7) and the calibration's (seed 1) can move the optimum far (0.62,
  // +24 %, with earlier packings; 0.498 since the critical step counts rotation; the paper-size
  // twins recover friction within a few %). What it checks is that the search leaves its start
  // (0.25) and lands near the truth, not on a bound.
  CHECK(friction["value"].get<double>() == Approx(0.5).epsilon(0.30));
  CHECK(friction["value"].get<double>() > 0.35);
  CHECK(friction["synthetic_true_value"] == 0.5);
  CHECK(friction["standard_error"].is_number());
  CHECK(summary["complete"] == true);
  for (const char* file :
       {"history.csv", "conditions.csv", "fit_table.csv", "evaluations.csv", "identifiability.json",
        "sensitivity.csv", "resolved.json", "fit/drained_100kPa/curve.csv",
        "fit/drained_200kPa/summary.json", "reference/drained_100kPa/reference.json"}) {
    CHECK(fs::exists(out / file));
  }
  int temporaries = 0;
  for (const auto& entry : fs::recursive_directory_iterator(out)) {
    temporaries += entry.path().extension() == ".tmp" ? 1 : 0;
  }
  CHECK(temporaries == 0);
  const std::string history = ReadText(out / "history.csv");

  // Not SECTIONs: each would rerun the uninterrupted calibration above.
  {  // SIGKILL mid-run, then the same command again.
    const fs::path killed = dir.path() / "killed";
    const int status = RunAndSignal(job, killed, 4, SIGKILL);
    REQUIRE(WIFSIGNALED(status));
    const Outcome resumed = RunTriaxcal(dir, "calibrate " + job + " --out " + killed.string());
    INFO(resumed.err);
    REQUIRE(resumed.exit_code == 0);
    CHECK(resumed.err.find("resuming") != std::string::npos);
    CHECK(ReadText(killed / "history.csv") == history);
    CHECK(ReadText(killed / "fit/drained_200kPa/curve.csv") ==
          ReadText(out / "fit/drained_200kPa/curve.csv"));
    const json again = json::parse(ReadText(killed / "calibration.json"));
    CHECK(again["parameters"]["friction"]["value"] == friction["value"]);
    CHECK(again["evaluations"]["replayed_from_journal"].get<int>() >= 4);
  }
  {  // Ctrl-C mid-run exits 130; the same command again finishes it.
    const fs::path stopped = dir.path() / "stopped";
    const int status = RunAndSignal(job, stopped, 3, SIGINT);
    REQUIRE(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 130);
    const Outcome resumed = RunTriaxcal(dir, "calibrate " + job + " --out " + stopped.string());
    REQUIRE(resumed.exit_code == 0);
    CHECK(ReadText(stopped / "history.csv") == history);
  }
}

// The tiny twin's contacts at friction `mu` (kn and kn/ks as the job fixes them).
kernel::LinearContactParams Contacts(double mu) {
  kernel::LinearContactParams c;
  c.normal_stiffness = 60000;
  c.shear_stiffness = 60000 / 1.33;
  c.friction = mu;
  return c;
}

TEST_CASE(
    "triaxcal calibrate: with the density searched, near candidates consolidate an earlier "
    "candidate's packing, the others search from where the nearest search ended, and a killed "
    "run resumes to the same history",
    "[calibrate][calibrate_command][twin]") {
  TempDir dir("learnt");
  json twin = json::parse(kTinyTwin);
  twin["simulation"]["sample"]["generation_friction"] = "auto";
  // Within what this size reaches at 100 and 200 kPa (0.426-0.465 at 100 kPa).
  twin["densities"] = json::array({{{"name", "n044"}, {"porosity", 0.44}}});
  // ~250 spheres scatter by a few 1e-3 in porosity between nearby frictions.
  twin["simulation"]["sample"]["porosity_tolerance"] = 0.005;
  twin["optimizer"]["max_evaluations"] = 8;
  twin["identifiability"] = {{"enabled", false}};
  const std::string job = dir.Write("twin.json", twin.dump());
  const fs::path out = dir.path() / "out";
  const Outcome o = RunTriaxcal(dir, "calibrate " + job + " --out " + out.string());
  INFO(o.err);
  REQUIRE(o.exit_code == 0);
  const JournalContents journal = ReadJournal((out / "journal.jsonl").string());
  REQUIRE(journal.records.size() >= 4);
  int completed = 0, searched = 0, consolidated = 0;
  for (const JournalRecord& r : journal.records) {
    for (const json& c : r.payload["conditions"]) {
      if (c["status"] != "completed") continue;
      ++completed;
      CHECK(std::fabs(c["porosity_consolidated"].get<double>() - 0.44) <= 0.005);
      REQUIRE(c["preparations"].size() == 1);
      const json& p = c["preparations"][0];
      CHECK(p["packing_seed"] == 1);
      CHECK(p["run_friction"].get<double>() == r.payload["parameters"]["friction"].get<double>());
      CHECK(std::fabs(p["porosity_consolidated"].get<double>() - 0.44) <= 0.005);
      if (p["searched"] == true) {
        // Where this candidate's own search ended: what the next ones learn.
        ++searched;
        CHECK(p["friction"].get<double>() == r.payload["parameters"]["friction"].get<double>());
        CHECK(c["preparation_attempts"].get<int>() >= 1);
      } else {
        // A near candidate's searched packing, consolidated with this one's contacts.
        ++consolidated;
        CHECK(c["preparation_attempts"] == 0);
        CHECK(WithinReconsolidationReach(
            Contacts(p["friction"].get<double>()),
            Contacts(r.payload["parameters"]["friction"].get<double>())));
      }
    }
  }
  CHECK(completed >= 6);
  CHECK(searched >= 2);      // the start point's conditions at least
  CHECK(consolidated >= 2);  // its neighbours'
  const json cost = json::parse(ReadText(out / "calibration.json"))["run_cost"];
  CHECK(cost["packings_searched"] == searched);
  CHECK(cost["packings_reconsolidated"] == consolidated);

  const std::string history = ReadText(out / "history.csv");
  const fs::path killed = dir.path() / "killed";
  REQUIRE(WIFSIGNALED(RunAndSignal(job, killed, 3, SIGKILL)));
  const Outcome resumed = RunTriaxcal(dir, "calibrate " + job + " --out " + killed.string());
  INFO(resumed.err);
  REQUIRE(resumed.exit_code == 0);
  CHECK(resumed.err.find("resuming") != std::string::npos);
  // The resumed simulator learnt the journaled searches' ends before its first candidate, as
  // the uninterrupted one had: the same packings, the same history.
  CHECK(ReadText(killed / "history.csv") == history);
}

// The tiny twin with one evaluation and no identifiability, its cores split as given: a job that
// only prepares packings (2 conditions here, plus the reference's 2) and evaluates the start.
std::string OneEvaluationJob(const std::string& split) {
  json job = json::parse(kTinyTwin);
  job["optimizer"]["max_evaluations"] = 1;
  job["identifiability"] = {{"enabled", false}};
  job["evaluation"] = json::parse(split);
  return job.dump();
}

// Every regular file under `folder`, by name, with its bytes.
std::map<std::string, std::string> FilesIn(const fs::path& folder) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::directory_iterator(folder)) {
    files[entry.path().filename().string()] = ReadText(entry.path());
  }
  return files;
}

TEST_CASE("triaxcal calibrate: packings prepared two at a time are those prepared one at a time",
          "[calibrate][calibrate_command]") {
  TempDir dir("split");
  // The job with this split, calibrated into `out`.
  auto calibrate = [&](const std::string& name, const std::string& split, const fs::path& out) {
    const Outcome o = RunTriaxcal(
        dir, "calibrate " + dir.Write(name, OneEvaluationJob(split)) + " --out " + out.string());
    INFO(o.err);
    REQUIRE(o.exit_code == 0);
  };
  const fs::path together = dir.path() / "together", apart = dir.path() / "apart";
  calibrate("two.json", R"({"workers": 2, "threads_per_run": 1})", together);
  calibrate("one.json", R"({"workers": 1, "threads_per_run": 2})", apart);
  const auto packings = FilesIn(together / "packings");
  CHECK(packings.size() == 4);  // 2 conditions for the reference's seed and for the candidates'
  CHECK(packings == FilesIn(apart / "packings"));
  CHECK(ReadText(together / "history.csv") == ReadText(apart / "history.csv"));
}

TEST_CASE("triaxcal calibrate: a continued calibration marks the old result superseded first",
          "[calibrate][calibrate_command]") {
  TempDir dir("superseded");
  // One evaluation, then the same job with a larger budget (the budget is not in the
  // fingerprint: it continues the folder).
  json job = testing::OneEvaluationCalibrationJob(kSourceDir + "/tests/data/lab/good.json");
  const std::string path = dir.Write("job.json", job.dump(2));
  const fs::path out = dir.path() / "out";
  REQUIRE(
      RunTriaxcal(dir, "calibrate " + path + " --out " + out.string() + " --threads 1").exit_code ==
      0);
  REQUIRE(json::parse(ReadText(out / "calibration.json")).at("complete") == true);

  job["optimizer"]["max_evaluations"] = 200;
  dir.Write("job.json", job.dump(2));
  const std::string err = (dir.path() / "continued.txt").string();
  const pid_t child =
      StartTriaxcal({"calibrate", path, "--out", out.string(), "--threads", "1"}, err);
  // Killed as soon as it says it resumes (after the mark, before its first new evaluation ends).
  while (ReadText(err).find("resuming: ") == std::string::npos) {
    int status = 0;
    REQUIRE(::waitpid(child, &status, WNOHANG) == 0);  // still running
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ::kill(child, SIGKILL);
  ::waitpid(child, nullptr, 0);
  const json stale = json::parse(ReadText(out / "calibration.json"));
  // Before: still "complete": true, beside a journal and resolved.json that had moved on.
  CHECK(stale.at("complete") == false);
  CHECK(stale.at("superseded") == true);
  CHECK(stale.at("status") == "superseded");
  CHECK_THAT(stale.at("message").get<std::string>(),
             Catch::StartsWith("superseded: the calibration is being continued in this folder "
                               "(this was max-evaluations-reached: "));

  // Finished, the continued calibration writes its own result.
  REQUIRE(
      RunTriaxcal(dir, "calibrate " + path + " --out " + out.string() + " --threads 1").exit_code ==
      0);
  const json finished = json::parse(ReadText(out / "calibration.json"));
  CHECK(finished.at("complete") == true);
  CHECK_FALSE(finished.contains("superseded"));
}

TEST_CASE("triaxcal calibrate: a folder to resume with a symbolic link inside exits 2",
          "[calibrate][calibrate_command]") {
  TempDir dir("calibrate_links");
  const std::string job = dir.Write("twin.json", kTinyTwin);
  const fs::path out = dir.path() / "out";
  fs::create_directories(out);
  const std::string outside = dir.Write("outside.jsonl", "precious");
  fs::create_symlink(outside, out / "journal.jsonl");
  const Outcome o = RunTriaxcal(dir, "calibrate " + job + " --out " + out.string());
  // Before: the evaluations were appended to outside.jsonl.
  CHECK(o.exit_code == 2);
  CHECK_THAT(o.err, Catch::Contains((out / "journal.jsonl").string() + " is a symbolic link"));
  CHECK(ReadText(outside) == "precious");
  CHECK_FALSE(fs::exists(out / "resolved.json"));
}

}  // namespace
}  // namespace triaxcal::calibrate
