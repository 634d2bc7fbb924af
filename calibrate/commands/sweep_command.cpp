// `triaxcal sweep <sweep.json> --out <dir> [--workers N] [--threads N] [--quiet]`: the points of a
// sweep job (calibrate/study/sweep.h) run through the evaluation layer, journaled, resumable.
//
// Order, so that bad input writes nothing: parse the command line, the job and every point's run
// job (PlanSweep), then check <dir> (absent, empty, or a sweep of this job to resume). Running the
// same command again after a kill or Ctrl-C resumes: journaled points are not rerun.
// Exit codes: 0 every point completed; 1 a point failed physically (its status and message are in
// table.csv; the others still ran); 2 bad input (ConfigError, from main); 130, 143 or 129 stopped
// by Ctrl-C, SIGTERM or SIGHUP (calibrate/commands/interrupt.h).
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "calibrate/commands/commands.h"
#include "calibrate/commands/interrupt.h"
#include "calibrate/study/sweep.h"
#include "kernel/core/error.h"

namespace triaxcal::calibrate {
namespace {

constexpr int kExitCompleted = 0;
constexpr int kExitPointFailed = 1;
// A stop request exits InterruptGuard::ExitCode(): 128 + the signal.

struct SweepArguments {
  std::string job_path, out;
  BatchOptions batch;
  bool quiet = false;
};

int Run(const SweepArguments& arguments) {
  const std::string& job_path = arguments.job_path;
  const std::string& out = arguments.out;
  const bool quiet = arguments.quiet;

  const SweepJob job = LoadSweepJob(job_path);
  try {
    PlanSweep(job);  // every point's run job, validated before anything is written
  } catch (const ConfigError& error) {
    throw ConfigError(job_path + ": " + error.what());
  }

  InterruptGuard interrupt;
  SweepRunOptions options;
  options.batch = arguments.batch;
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

}  // namespace

CommandAction DeclareSweepCommand(CLI::App* app) {
  auto arguments = std::make_shared<SweepArguments>();
  DescribeCommand(app, "sensitivity sweep over micro-parameters, porosity, pressure (resumable)",
                  "triaxcal sweep experiments/sweeps/quick_oat.json --out out/quick_oat");
  app->add_option("sweep-file", arguments->job_path,
                  "a sweep job (experiments/README.md, \"Sweeps\")")
      ->required()
      ->type_name("FILE");
  AddOutOption(app, &arguments->out,
               "output folder: new, empty, or this sweep's (it resumes from its\n"
               "journal)");
  app->add_option("--workers", arguments->batch.workers,
                  "points run at once, 1 to 1024 (default: from the cores)")
      ->type_name("N")
      ->check(IntegerIn(1, 1024));
  AddThreadsOption(app, &arguments->batch.threads_per_run,
                   "threads per point, 1 to 1024 (default: from the cores)");
  AddQuietFlag(app, &arguments->quiet, "no progress lines");
  AddRunTimeoutOption(app, &arguments->batch.run_timeout_s);
  return [arguments] { return Run(*arguments); };
}

int RunSweepCommand(const std::vector<std::string>& args) {
  return RunCommandLine("sweep", DeclareSweepCommand, args);
}

}  // namespace triaxcal::calibrate
