// `triaxcal batch <jobs.json> --out <dir> [--quiet]`: the jobs of a list (calibrate/study/batch.h),
// each dispatched to its command's entry point (commands.h) in a child process. Running the same
// command again resumes: finished jobs are skipped.
// Exit codes: 0 every job completed; 1 a job did not (see batch_summary.csv); 2 a bad job list
// (ConfigError, from main); 130, 143 or 129 stopped by
// Ctrl-C, SIGTERM or SIGHUP (calibrate/commands/interrupt.h).
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "calibrate/commands/commands.h"
#include "calibrate/commands/interrupt.h"
#include "calibrate/study/batch.h"
#include "kernel/core/error.h"

namespace triaxcal::calibrate {

namespace {

constexpr int kExitCompleted = 0;
constexpr int kExitJobFailed = 1;
// A stop request exits InterruptGuard::ExitCode(): 128 + the signal.

int Run(const std::string& list_path, const std::string& out, bool quiet) {
  const std::vector<BatchJob> jobs = LoadBatchJobs(list_path);

  InterruptGuard interrupt;
  BatchRunOptions options;
  options.commands[BatchJobKind::kRun] = RunRunCommand;
  options.commands[BatchJobKind::kSweep] = RunSweepCommand;
  options.commands[BatchJobKind::kCalibrate] = RunCalibrateCommand;
  options.keep_going = [] { return !InterruptGuard::StopRequested(); };
  options.on_job_process = [](int pid) { InterruptGuard::ForwardTo(pid); };
  if (!quiet) {
    options.log = [](const std::string& line) {
      std::printf("%s\n", line.c_str());
      std::fflush(stdout);
    };
  }
  const std::vector<BatchJobOutcome> outcomes = RunBatch(jobs, out, options);

  bool all_completed = true, stopped = false;
  for (const BatchJobOutcome& o : outcomes) {
    all_completed = all_completed && o.status == "completed";
    stopped = stopped || o.status == "stopped" || o.status == "not_started";
  }
  if (!quiet) {
    std::printf("%-24s %-9s %-12s %9s  %s\n", "job", "kind", "status", "wall_s", "message");
    for (const BatchJobOutcome& o : outcomes) {
      std::printf("%-24s %-9s %-12s %9.1f  %s%s\n", o.name.c_str(), BatchJobKindName(o.kind),
                  o.status.c_str(), o.wall_time_s,
                  o.from_previous_batch ? "(finished in a previous batch) " : "",
                  o.message.c_str());
    }
    std::printf("summary in %s/batch_summary.csv\n", out.c_str());
  }
  if (stopped) {
    std::fprintf(stderr,
                 "triaxcal batch: stopped on request; run the same command again to resume\n");
    return InterruptGuard::ExitCode();
  }
  return all_completed ? kExitCompleted : kExitJobFailed;
}

}  // namespace

CommandAction DeclareBatchCommand(CLI::App* app) {
  struct Arguments {
    std::string list_path, out;
    bool quiet = false;
  };
  auto arguments = std::make_shared<Arguments>();
  DescribeCommand(app, "runs, sweeps and calibrations unattended (resumable)",
                  "triaxcal batch experiments/sweeps/batch_quick.json --out out/batch_quick");
  app->add_option("job-list", arguments->list_path,
                  "a batch list (experiments/README.md, \"Batches\")")
      ->required()
      ->type_name("FILE");
  AddOutOption(app, &arguments->out,
               "output folder: one subfolder per job, batch_summary.csv (this\n"
               "batch's: it resumes, skipping finished jobs)");
  AddQuietFlag(app, &arguments->quiet, "no progress lines");
  return [arguments] { return Run(arguments->list_path, arguments->out, arguments->quiet); };
}

}  // namespace triaxcal::calibrate
