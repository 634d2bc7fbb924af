// The job files shipped under experiments/: each parses as the command it is for parses it, and
// experiments/README.md's table of jobs names every one of them and nothing that is not there.
// The table is what a user chooses a job from, so a job it omits, or a name it still gives after a
// rename, is a defect this test reports.
#include <fnmatch.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "calibrate/fit/calibration_config.h"
#include "calibrate/job/config.h"
#include "calibrate/study/batch.h"
#include "calibrate/study/sweep.h"

namespace triaxcal::calibrate {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const fs::path kExperiments = fs::path(TRIAXCAL_SOURCE_DIR) / "experiments";

enum class JobKind { kRun, kSweep, kCalibration, kBatch };

// A job file says what it is by its top-level keys (the schemas of experiments/README.md).
JobKind KindOf(const fs::path& path) {
  std::ifstream in(path);
  const json document = json::parse(in);
  if (document.contains("jobs")) return JobKind::kBatch;
  if (document.contains("base")) return JobKind::kSweep;
  if (document.contains("conditions")) return JobKind::kCalibration;
  return JobKind::kRun;
}

// Every .json under experiments/ except what commands wrote (the results/ folders).
std::vector<fs::path> ShippedJobFiles() {
  std::vector<fs::path> files;
  for (auto it = fs::recursive_directory_iterator(kExperiments);
       it != fs::recursive_directory_iterator(); ++it) {
    if (it->is_directory() && it->path().filename() == "results") {
      it.disable_recursion_pending();
      continue;
    }
    if (it->is_regular_file() && it->path().extension() == ".json") files.push_back(it->path());
  }
  return files;
}

void CheckParses(const fs::path& path, JobKind kind) {
  INFO(path.string());
  switch (kind) {
    case JobKind::kRun: {
      const RunConfig config = LoadRunConfig(path.string());
      for (std::size_t i = 0; i < config.confining_stresses.size(); ++i) {
        CHECK_NOTHROW(OptionsForConfining(config, i).Validate());
      }
      break;
    }
    case JobKind::kSweep:
      CHECK_NOTHROW(PlanSweep(LoadSweepJob(path.string())));
      break;
    case JobKind::kCalibration:
      CHECK_NOTHROW(LoadCalibrationJob(path.string()));
      break;
    case JobKind::kBatch:
      for (const BatchJob& job : LoadBatchJobs(path.string())) {
        INFO(job.name);
        REQUIRE(fs::is_regular_file(job.job_path));
        const JobKind expected = job.kind == BatchJobKind::kRun     ? JobKind::kRun
                                 : job.kind == BatchJobKind::kSweep ? JobKind::kSweep
                                                                    : JobKind::kCalibration;
        CHECK(KindOf(job.job_path) == expected);
        CheckParses(job.job_path, expected);
      }
      break;
  }
}

// The job files that the table of experiments/README.md's section "The jobs" names: the
// backquoted .json names in the first cell of each row (a name may hold a '*', as in
// `paper/reproduce/*.json`).
std::vector<std::string> JobNamesInReadmeTable() {
  std::ifstream in(kExperiments / "README.md");
  std::vector<std::string> names;
  const std::regex quoted("`([^`]+\\.json)`");
  bool in_section = false;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("## ", 0) == 0) in_section = line == "## The jobs";
    if (!in_section || line.rfind("| `", 0) != 0) continue;
    const std::string first_cell = line.substr(1, line.find('|', 1) - 1);
    for (std::sregex_iterator m(first_cell.begin(), first_cell.end(), quoted), end; m != end; ++m) {
      names.push_back((*m)[1]);
    }
  }
  return names;
}

TEST_CASE("every job file shipped under experiments parses as its kind", "[calibrate][jobs]") {
  int runs = 0, sweeps = 0, calibrations = 0, batches = 0;
  for (const fs::path& path : ShippedJobFiles()) {
    const JobKind kind = KindOf(path);
    CheckParses(path, kind);
    (kind == JobKind::kRun           ? runs
     : kind == JobKind::kSweep       ? sweeps
     : kind == JobKind::kCalibration ? calibrations
                                     : batches) += 1;
  }
  // The paper's matrix and rate study, the quick job, the verification cases; the quick and
  // paper sweeps and the contact-law sweeps; the twins, Fundao, KFS; two batch lists.
  CHECK(runs >= 20);
  CHECK(sweeps >= 6);
  CHECK(calibrations >= 5);
  CHECK(batches >= 2);
}

TEST_CASE("experiments/README.md's table of jobs names every shipped job file and no other",
          "[calibrate][jobs]") {
  const std::vector<std::string> names = JobNamesInReadmeTable();
  REQUIRE(!names.empty());
  std::set<std::string> named;
  for (const std::string& name : names) {
    INFO("experiments/README.md names `" << name << "`");
    bool matched = false;
    for (const fs::path& path : ShippedJobFiles()) {
      const std::string relative = fs::relative(path, kExperiments).generic_string();
      if (fnmatch(name.c_str(), relative.c_str(), FNM_PATHNAME) == 0) {
        named.insert(relative);
        matched = true;
      }
    }
    CHECK(matched);
  }
  for (const fs::path& path : ShippedJobFiles()) {
    const std::string relative = fs::relative(path, kExperiments).generic_string();
    INFO(relative << " is in no row of experiments/README.md's table of jobs");
    CHECK(named.count(relative) == 1);
  }
}

}  // namespace
}  // namespace triaxcal::calibrate
