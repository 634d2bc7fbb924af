// `triaxcal sweep <sweep.json> --out <dir> [--workers N] [--threads N] [--quiet]`: the points of a
// sweep job (calibrate/study/sweep.h) run through the evaluation layer, journaled, resumable.
//
// Order, so that bad input writes nothing: parse the arguments, the job and every point's run job
// (PlanSweep), then check <dir> (absent, empty, or a sweep of this job to resume). Running the
// same command again after a kill or Ctrl-C resumes: journaled points are not rerun.
// Exit codes: 0 every point completed; 1 a point failed physically (its status and message are in
// table.csv; the others still ran); 2 bad input (ConfigError, from main); 130, 143 or 129 stopped
// by Ctrl-C, SIGTERM or SIGHUP (calibrate/commands/interrupt.h).
#include <cstdio>
#include <string>
#include <vector>

#include "calibrate/commands/arguments.h"
#include "calibrate/commands/commands.h"
#include "calibrate/commands/interrupt.h"
#include "calibrate/study/sweep.h"
#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

constexpr int kExitCompleted = 0;
constexpr int kExitPointFailed = 1;
// A stop request exits InterruptGuard::ExitCode(): 128 + the signal.

constexpr const char* kUsage =
    "triaxcal sweep <sweep.json> --out <dir> [--workers N] [--threads N] [--quiet]";

}  // namespace

int RunSweepCommand(const std::vector<std::string>& args) {
  std::string job_path, out;
  BatchOptions batch;
  bool quiet = false;
  ArgumentReader reader("sweep", args);
  while (reader.More()) {
    std::string positional;
    if (reader.OutThreadsQuiet(&out, &batch.threads_per_run, &quiet)) continue;
    if (reader.Option("--workers")) {
      batch.workers = static_cast<int>(reader.Integer(1, 1024));
    } else if (job_path.empty() && reader.Positional(&positional)) {
      job_path = positional;
    } else {
      reader.Unknown();
    }
  }
  if (job_path.empty()) throw ConfigError(std::string("sweep: needs a sweep file: ") + kUsage);
  if (out.empty()) throw ConfigError("sweep: --out <dir> is required");

  const SweepJob job = LoadSweepJob(job_path);
  try {
    PlanSweep(job);  // every point's run job, validated before anything is written
  } catch (const ConfigError& error) {
    throw ConfigError(job_path + ": " + error.what());
  }

  InterruptGuard interrupt;
  SweepRunOptions options;
  options.batch = batch;
  options.keep_going = [] { return !InterruptGuard::StopRequested(); };
  if (!quiet) {
    options.log = [](const std::string& line) {
      std::printf("%s\n", line.c_str());
      std::fflush(stdout);
    };
  }
  const SweepOutcome outcome = RunSweep(job, out, options);

  if (!quiet) {
    std::printf(
        "sweep: %zu points, %zu distinct runs (%zu from the journal, %zu run now): %zu completed, "
        "%zu failed, %zu pending; %.1f s\n",
        outcome.points, outcome.runs, outcome.replayed, outcome.computed, outcome.completed,
        outcome.failed, outcome.points - outcome.completed - outcome.failed, outcome.wall_time_s);
    std::printf("outputs in %s (table.csv, sweep_summary.json)\n", out.c_str());
  }
  if (outcome.stopped) {
    std::fprintf(stderr,
                 "triaxcal sweep: stopped on request; run the same command again to resume from "
                 "%s/journal.jsonl\n",
                 out.c_str());
    return InterruptGuard::ExitCode();
  }
  if (outcome.failed > 0) {
    std::fprintf(stderr,
                 "triaxcal sweep: %zu of %zu points failed (status and message in %s/table.csv)\n",
                 outcome.failed, outcome.points, out.c_str());
    return kExitPointFailed;
  }
  return kExitCompleted;
}

}  // namespace triaxcal::calibrate
