// `triaxcal calibrate <job.json> --out <dir> [--threads N] [--quiet]`: fit DEM micro-parameters to
// lab (or synthetic twin) triaxial curves (calibrate/fit/calibration.h), outputs as in
// calibrate/fit/calibration_outputs.h.
//
// Resume: a <dir> that holds the journal of the same job is resumed (finished evaluations are
// replayed, not recomputed); a <dir> with another job's journal, or non-empty without a journal,
// is refused before anything is written. Exit codes: 0 the calibration finished; 1 it finished
// but no evaluation succeeded (every simulation failed); 2 bad input (ConfigError, from main);
// 130, 143 or 129 stopped by Ctrl-C, SIGTERM or SIGHUP (the journal keeps every finished
// evaluation: run the same command again to continue).
//
// How a candidate's conditions share the cores (BatchOptions): one single-threaded run per core
// at a time, unless the job's "evaluation" section says otherwise. Measured on this project's
// 2-core machine (experiments/README.md, "Splitting the cores"): two single-threaded paper-size
// runs side by side step 2.76e7 particles/s together, one 2-thread run 2.05e7, so a batch
// finishes 1.3 times sooner split; and 2-thread runs slow down badly when other work shares the
// cores (each step's barrier waits for a descheduled thread).

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

#include "calibrate/commands/batch_progress_line.h"
#include "calibrate/commands/commands.h"
#include "calibrate/commands/interrupt.h"
#include "calibrate/distributed/ranks.h"
#include "calibrate/evaluation.h"
#include "calibrate/fit/calibration.h"
#include "calibrate/fit/calibration_config.h"
#include "calibrate/fit/calibration_outputs.h"
#include "calibrate/fit/dem_simulator.h"
#include "calibrate/io/input_file.h"
#include "calibrate/io/journal.h"
#include "calibrate/output/run_outputs.h"
#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

namespace fs = std::filesystem;

constexpr int kExitFinished = 0;
constexpr int kExitAllFailed = 1;
// A stop request (Ctrl-C, SIGTERM, SIGHUP: calibrate/commands/interrupt.h) exits
// InterruptGuard::ExitCode(): no new evaluation starts and the running one is abandoned (it is
// not journaled, so a resume recomputes it). A second signal kills at once; the journal is safe
// either way (calibrate/io/journal.h).

// Refuses an --out that cannot be this job's: a file, a non-empty folder without a journal, or
// a journal of another job. Returns true when a journal of this job is there (resume).
bool CheckOutputDirectory(const std::string& command, const std::string& out,
                          const CalibrationJob& job) {
  std::error_code error;
  const fs::file_status status = fs::status(out, error);
  if (!fs::exists(status)) return false;
  if (!fs::is_directory(status)) {
    throw ConfigError(command + " --out " + out + ": exists and is not a directory");
  }
  if (fs::is_empty(out, error)) return false;
  const fs::path journal = fs::path(out) / kJournalFile;
  RefuseSymbolicLinksInside(command, out);
  if (!fs::exists(journal)) {
    throw ConfigError(command + " --out " + out + ": directory is not empty and holds no " +
                      kJournalFile +
                      " (choose a new one; a calibration resumes only from its own journal)");
  }
  const JournalContents contents = ReadJournal(journal.string());
  if (contents.fingerprint != job.fingerprint) {
    throw JournalError(command + " --out " + out + ": " + journal.string() +
                       " was written by another job (fingerprint '" + contents.fingerprint +
                       "', this job's is '" + job.fingerprint +
                       "'): choose a new --out, or run the job that wrote it");
  }
  return true;
}

// A calibration continued in its folder (a larger budget, or after a stop) makes the result
// there stale. It is marked so before the search starts: killed before it finishes, the
// continued run used to leave the old calibration.json saying "complete": true beside a
// journal and resolved.json that had moved on. The finished run writes a new one.
void MarkResultSuperseded(const fs::path& out) {
  const fs::path path = out / "calibration.json";
  std::error_code error;
  if (!fs::is_regular_file(fs::symlink_status(path, error))) return;
  nlohmann::ordered_json result = nlohmann::ordered_json::parse(
      ReadInputFile(path.string(), "calibration result"), nullptr, /*allow_exceptions=*/false);
  if (!result.is_object() || !result.value("complete", false)) return;
  result["complete"] = false;
  result["superseded"] = true;
  result["message"] = "superseded: the calibration is being continued in this folder (this was " +
                      result.value("status", std::string("?")) + ": " +
                      result.value("message", std::string()) + ")";
  result["status"] = "superseded";
  WriteFilesAtomically({{path.string(), result.dump(2) + "\n"}});
}

std::string Elapsed(std::chrono::steady_clock::time_point start) {
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  char text[32];
  std::snprintf(text, sizeof text, "%7.1f s", s);
  return text;
}

std::string Value(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.5g", v);
  return text;
}

void PrintReport(const CalibrationJob& job, const CalibrationResult& result,
                 const std::string& out) {
  std::printf("calibration: %s\n", result.optimizer.message.c_str());
  std::printf("evaluations: %zu journaled (%d computed now, %d replayed); wall time %.1f s\n",
              result.records.size(), result.computed_evaluations, result.replayed_evaluations,
              result.wall_time_s);
  std::printf("best objective %s at evaluation %d\n", Value(result.best_objective).c_str(),
              result.best_record);
  std::printf("%-22s %12s %12s %12s %10s  %s\n", "parameter", "value", "std_error_GN",
              "std_error_sc", "true", "flags");
  const std::vector<ParameterSpec>& specs = job.parameters.parameters();
  for (std::size_t i = 0; i < specs.size(); ++i) {
    if (specs[i].fixed) continue;
    std::string error = "-", scatter = "-", flags;
    if (result.identifiability) {
      for (const ParameterIdentifiability& p : result.identifiability->parameters) {
        if (p.name != specs[i].name) continue;
        if (p.standard_error) error = Value(*p.standard_error);
        if (p.scatter_standard_error) scatter = Value(*p.scatter_standard_error);
        for (const std::string& f : p.flags) flags += (flags.empty() ? "" : ",") + f;
        if (flags.empty()) flags = "identifiable";
      }
    }
    const std::string truth =
        job.reference == ReferenceKind::kSynthetic ? Value(job.synthetic.values[i]) : "-";
    std::printf("%-22s %12s %12s %12s %10s  %s\n", specs[i].name.c_str(),
                Value(result.best_values[i]).c_str(), error.c_str(), scatter.c_str(), truth.c_str(),
                flags.c_str());
  }
  std::printf("%-24s %10s %10s %8s %9s %9s %10s %10s %8s\n", "condition", "ref_q_kPa", "sim_q_kPa",
              "q_err_%", "ref_eps_%", "sim_eps_%", "ref_E_MPa", "sim_E_MPa", "nrmse");
  const JournalRecord* best = nullptr;
  for (const JournalRecord& r : result.records) {
    if (r.index == result.best_record) best = &r;
  }
  for (std::size_t c = 0; c < job.conditions.size(); ++c) {
    const ReferenceCurve& ref = result.references[c];
    const nlohmann::json sim =
        best != nullptr ? best->payload["conditions"][c] : nlohmann::json::object();
    auto get = [&](const char* key) {
      return sim.contains(key) && sim[key].is_number() ? Value(sim[key].get<double>())
                                                       : std::string("-");
    };
    std::string error = "-";
    if (sim.contains("peak_relative_error") && sim["peak_relative_error"].is_number()) {
      error = Value(100.0 * sim["peak_relative_error"].get<double>());
    }
    std::printf("%-24s %10s %10s %8s %9s %9s %10s %10s %8s\n", job.conditions[c].name.c_str(),
                Value(ref.peak_kPa).c_str(), get("peak_kPa").c_str(), error.c_str(),
                Value(ref.strain_at_peak_pct).c_str(), get("strain_at_peak_pct").c_str(),
                Value(ref.modulus_MPa).c_str(), get("modulus_MPa").c_str(),
                get("deviator_nrmse").c_str());
  }
  for (const std::string& note : result.notes) std::printf("note: %s\n", note.c_str());
  std::printf("outputs in %s\n", out.c_str());
}

}  // namespace

CommandAction DeclareCalibrateCommand(CLI::App* app) {
  struct Arguments {
    std::string job_path, out;
    int threads = 0;  // 0: all cores
    bool quiet = false;
    double run_timeout_s = 0.0;  // 0: none
  };
  auto arguments = std::make_shared<Arguments>();
  DescribeCommand(app, "fit DEM micro-parameters to lab (or synthetic twin) curves (resumable)",
                  "triaxcal calibrate experiments/fundao/fundao_quick.json --out out/fundao_quick");
  app->add_option("job-file", arguments->job_path,
                  "a calibration job (experiments/README.md, \"Calibration\")")
      ->required()
      ->type_name("FILE");
  AddOutOption(app, &arguments->out,
               "output folder: new, empty, or this job's (it resumes from\n"
               "journal.jsonl)");
  AddThreadsOption(app, &arguments->threads, "cores to use, 1 to 1024 (default: all)");
  AddQuietFlag(app, &arguments->quiet, "no progress lines");
  AddRunTimeoutOption(app, &arguments->run_timeout_s);
  return [arguments] {
    // Everything that can be refused, refused before anything is written.
    const CalibrationJob job = LoadCalibrationJob(arguments->job_path);
    return CalibrateInto("calibrate", job, arguments->job_path, arguments->out, arguments->threads,
                         arguments->quiet, arguments->run_timeout_s);
  };
}

int RunCalibrateCommand(const std::vector<std::string>& args) {
  return RunCommandLine("calibrate", DeclareCalibrateCommand, args);
}

int CalibrateInto(const std::string& command, const CalibrationJob& job,
                  const std::string& job_label, const std::string& out, int threads, bool quiet,
                  double run_timeout_s) {
  // 1. The output folder: new, empty or this job's (a resume), refused before anything is written.
  const bool resume = CheckOutputDirectory(command, out, job);
  distributed::Barrier();  // every rank has looked at --out before rank 0 writes into it
  std::error_code error;
  fs::create_directories(out, error);
  if (error) throw ConfigError(command + " --out " + out + ": cannot create: " + error.message());
  if (resume) MarkResultSuperseded(out);
  WriteFilesAtomically({{(fs::path(out) / "resolved.json").string(), job.resolved.dump(2) + "\n"}});

  // 2. The split of the cores (see the file comment).
  const int cores = threads > 0 ? threads : AvailableCores();
  const int conditions = static_cast<int>(job.conditions.size());
  DemSimulatorOptions sim;
  sim.batch.workers = job.evaluation.workers > 0 ? job.evaluation.workers
                                                 : std::max(1, std::min(cores, conditions));
  sim.batch.threads_per_run = job.evaluation.threads_per_run > 0
                                  ? job.evaluation.threads_per_run
                                  : std::max(1, cores / sim.batch.workers);
  sim.batch.run_timeout_s = run_timeout_s;
  sim.packing_folder = (fs::path(out) / "packings").string();
  sim.keep_going = [] { return !InterruptGuard::StopRequested(); };
  const auto start = std::chrono::steady_clock::now();
  // Between the evaluation lines, a batch's progress (calibrate/commands/batch_progress_line.h):
  // a line rewritten in place on a terminal, a line every few seconds in a log. Both it and the
  // log lines are printed under one lock, the live line cleared before a log line.
  auto batch_line = std::make_shared<BatchProgressLine>(
      ProgressModeFor(quiet), stderr, [start] { return "[" + Elapsed(start) + "] "; });
  auto print_lock = std::make_shared<std::mutex>();
  auto log = [quiet, start, batch_line, print_lock](const std::string& line) {
    if (quiet) return;
    const std::lock_guard<std::mutex> hold(*print_lock);
    batch_line->Clear();
    std::fprintf(stderr, "[%s] %s\n", Elapsed(start).c_str(), line.c_str());
    std::fflush(stderr);
  };
  sim.log = log;
  sim.on_batch_progress = [batch_line, print_lock](const BatchProgress& p) {
    const std::lock_guard<std::mutex> hold(*print_lock);
    batch_line->Report(p);
  };
  log(std::string(resume ? "resuming" : "starting") + " " + job_label + ": " +
      std::to_string(conditions) + " conditions (" +
      (job.reference == ReferenceKind::kLab ? "lab" : "SYNTHETIC twin") + "), " +
      std::to_string(job.parameters.dimension()) + " free parameters; " +
      std::to_string(sim.batch.workers) + " concurrent runs x " +
      std::to_string(sim.batch.threads_per_run) + " threads" +
      (distributed::Distributed()
           ? " on each of " + std::to_string(distributed::Size()) + " MPI ranks"
           : std::string()));

  // 3. The calibration.
  InterruptGuard interrupt;
  DemSimulator simulator(job, sim);
  CalibrationOptions options;
  options.out_dir = out;
  options.stop_requested = InterruptGuard::StopFlag();
  options.log = log;
  options.on_record = [&simulator](const nlohmann::json& payload) { simulator.Learn(payload); };
  options.plan_as_of = [&simulator](std::optional<std::size_t> n) { simulator.PlanAsOf(n); };
  CalibrationResult result;
  bool stopped = false;
  try {
    result = RunCalibration(job, AsConditionSimulator(&simulator), options);
    stopped = result.optimizer.status == OptimizerStatus::kStopped;
  } catch (const CalibrationInterrupted&) {
    stopped = true;
    const fs::path journal = fs::path(out) / kJournalFile;
    // Stopped while the references or packings were made, the journal may not exist yet.
    if (fs::exists(journal)) result.records = ReadJournal(journal.string()).records;
  }
  if (stopped) {
    WriteFilesAtomically(
        {{(fs::path(out) / "history.csv").string(), HistoryCsv(job, result.records)}});
    std::fprintf(stderr,
                 "triaxcal %s: stopped on request after %zu journaled evaluations; run "
                 "the same command again to resume\n",
                 command.c_str(), result.records.size());
    return InterruptGuard::ExitCode();
  }
  WriteCalibrationOutputs(job, result, out, /*complete=*/true);
  if (!quiet) PrintReport(job, result, out);
  bool any_ok = false;
  for (const JournalRecord& r : result.records) any_ok |= r.status == "ok";
  if (!any_ok && command == "predict" && result.records.size() == 1) {
    // A prediction is one evaluation of every lab test: one test that cannot run fails it, and
    // the others' rows are still there.
    const nlohmann::json& payload = result.records.front().payload;
    const nlohmann::json failures = payload.value("failures", nlohmann::json::array());
    std::string names;
    for (const nlohmann::json& f : failures) {
      const std::string text = f.get<std::string>();
      names += (names.empty() ? "" : ", ") + text.substr(0, text.find(':'));
    }
    std::fprintf(stderr,
                 "triaxcal predict: %zu of %zu lab tests could not be run (%s: see the failure "
                 "column of %s/prediction_table.csv, which has every test's row)\n",
                 failures.size(), payload.value("conditions", nlohmann::json::array()).size(),
                 names.c_str(), out.c_str());
    return kExitAllFailed;
  }
  if (!any_ok) {
    std::fprintf(stderr, "triaxcal %s: every evaluation failed; see %s/evaluations.csv\n",
                 command.c_str(), out.c_str());
    return kExitAllFailed;
  }
  return kExitFinished;
}

}  // namespace triaxcal::calibrate
