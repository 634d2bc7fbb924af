// `triaxcal batch`: a list of runs, calibrations and sweeps run unattended, one after another,
// each in its own child process (so that a crash, an abort or a bad job file of one job cannot end
// the others), resumable, with one summary table at the end.
//
// Job list schema (units none; unknown keys rejected):
//   { "jobs": [ { "kind": "run" | "sweep" | "calibrate",     (required)
//                 "job": "<job file>",                        (required; relative to this file)
//                 "name": "<folder name>",                    (default: the job file's stem;
//                                                              letters, digits, '.', '_', '-';
//                                                              distinct)
//                 "threads": N },                             (optional: --threads N)
//               ... ] }
//
// Output directory:
//   <name>/              the job's --out (exactly what `triaxcal <kind> <job> --out <name>` writes)
//   <name>.log           the job's stdout and stderr, one block per attempt
//   <name>.status.json   written when the job's process ends: the build ("triaxcal":
//                        calibrate/output/build_info.h), status, exit code, wall time, the job
//                        file's fingerprint
//   batch_summary.csv    index, name, kind, job, status, exit_code, wall_time_s,
//                        from_previous_batch, out_dir, message (one row per job, list order)
// Job status: completed (exit 0); runs_failed (exit 1: it finished, but a simulation failed
// physically; details in its outputs); bad_input (exit 2: the job file, or a command this build
// lacks); error (exit 3: another exception, e.g. an I/O failure, which `triaxcal <kind>` alone
// would report as exit 1); stopped (130 or SIGINT: Ctrl-C); crashed (killed by another signal,
// e.g. an abort on a broken invariant, or another exit code); not_started (after a stop).
//
// Resume: running the batch again skips every job whose status file says completed or
// runs_failed for an unchanged job file (its outputs are complete: rerunning gives the same
// result) and runs the others again. A run job starts over in an emptied <name>/ (`triaxcal run`
// writes into a new directory); sweeps and calibrations resume in place from their journals.
#pragma once

#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace triaxcal::calibrate {

enum class BatchJobKind { kRun, kSweep, kCalibrate };

// "run", "sweep", "calibrate": the triaxcal subcommand of the kind.
const char* BatchJobKindName(BatchJobKind kind);

struct BatchJob {
  std::string name;
  BatchJobKind kind = BatchJobKind::kRun;
  std::string job_path;  // as given, resolved against the list's folder
  int threads = 0;       // 0 = the command's default
};

// Parses a job list; `list_dir` resolves relative job paths. ConfigError naming jobs[i].key. The
// job files themselves are read by their commands (a missing one fails that job only).
std::vector<BatchJob> ParseBatchJobs(const nlohmann::json& document, const std::string& list_dir);

// Reads and parses a job list file; messages start with "<path>: ".
std::vector<BatchJob> LoadBatchJobs(const std::string& path);

// A subcommand entry point (calibrate/commands/commands.h).
using CommandEntry = std::function<int(const std::vector<std::string>& args)>;

struct BatchRunOptions {
  // The entry point of each kind. A kind without one fails its jobs as bad_input.
  std::map<BatchJobKind, CommandEntry> commands;
  // Asked between jobs; false stops the batch (the remaining jobs are not started).
  std::function<bool()> keep_going;
  // One line per event (a job started, finished, skipped).
  std::function<void(const std::string&)> log;
  // Told the job's process id once it is started and 0 once it has ended, so that the command
  // can pass a SIGTERM or SIGHUP aimed at the batch on to the job (calibrate/commands/interrupt.h).
  std::function<void(int pid)> on_job_process;
};

struct BatchJobOutcome {
  std::string name;
  BatchJobKind kind = BatchJobKind::kRun;
  std::string job_path;
  std::string status;  // completed, runs_failed, bad_input, error, stopped, crashed, not_started
  int exit_code = -1;  // -1 when not started or killed by a signal
  double wall_time_s = 0.0;
  bool from_previous_batch = false;  // skipped: a previous invocation finished it
  std::string out_dir;
  std::string message;  // for a job that did not complete: its log's last error line
};

// Runs the jobs into `out_dir` (created; may hold a previous invocation's outputs) and writes
// batch_summary.csv. Returns one outcome per job. Jobs after a stop are "not_started".
std::vector<BatchJobOutcome> RunBatch(const std::vector<BatchJob>& jobs, const std::string& out_dir,
                                      const BatchRunOptions& options);

std::string BatchSummaryCsv(const std::vector<BatchJobOutcome>& outcomes);

}  // namespace triaxcal::calibrate
