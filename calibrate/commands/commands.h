// The triaxcal subcommands. Each command file declares its command line (a CommandDeclaration,
// calibrate/commands/command_line.h: description, options, example) and what runs with the
// parsed values; main.cpp adds the declarations to the `triaxcal` app. The Run*Command entry
// points take the arguments after the subcommand's name and return the exit code, for `batch`,
// which runs its jobs through them; bad input throws ConfigError (exit 2).
#pragma once

#include <string>
#include <vector>

#include "calibrate/commands/command_line.h"

namespace triaxcal::calibrate {

struct CalibrationJob;

// `triaxcal run <test.json> --out <dir> [--threads N] [--quiet]`: the triaxial tests of a job
// file (calibrate/job/config.h), outputs as in calibrate/output/run_outputs.h. Its action returns 0
// when every run completed, 1 when one failed physically, 130 when stopped by Ctrl-C.
CommandAction DeclareRunCommand(CLI::App* app);
int RunRunCommand(const std::vector<std::string>& args);

// `triaxcal sweep <sweep.json> --out <dir> [--workers N] [--threads N] [--quiet]`: a parameter
// sweep (calibrate/study/sweep.h), resumable. 0 when every point completed, 1 when a point failed
// physically, 130 when stopped by Ctrl-C.
CommandAction DeclareSweepCommand(CLI::App* app);
int RunSweepCommand(const std::vector<std::string>& args);

// `triaxcal calibrate <job.json> --out <dir> [--threads N] [--quiet]`: fits DEM micro-parameters
// to lab or synthetic twin curves (calibrate/fit/calibration.h), resumable from its journal. 0 when
// it finished, 1 when every evaluation failed, 130 when stopped by Ctrl-C.
CommandAction DeclareCalibrateCommand(CLI::App* app);
int RunCalibrateCommand(const std::vector<std::string>& args);

// What `calibrate` does with its parsed job, for it and `predict`: refuses an --out that is not
// empty and holds no journal of this job, writes resolved.json, runs (or resumes) the
// calibration and writes its outputs. `command` names the subcommand in messages, `job_label`
// the job in the first log line; `run_timeout_s` (0: none) limits each triaxial run
// (BatchOptions::run_timeout_s). Returns the exit code.
int CalibrateInto(const std::string& command, const CalibrationJob& job,
                  const std::string& job_label, const std::string& out, int threads, bool quiet,
                  double run_timeout_s = 0.0);

// `triaxcal predict <calibration-dir> <lab test .json>... --out <dir> [--density NAME]
// [--threads N] [--quiet]`: the calibrated parameters run on other lab tests
// (calibrate/commands/predict_command.cpp). 0 when every test ran, 1 when one failed.
CommandAction DeclarePredictCommand(CLI::App* app);

// `triaxcal import-lab <file.csv> --out <dir> --test-id ID --drainage drained|undrained
// --confining-kPa P --map axial_strain_pct=<column> --map deviator_kPa=<column> ...`: a user's
// own lab test converted to the triaxcal-lab-test/1 format (calibrate/lab/lab_import.h,
// calibrate/commands/import_lab_command.cpp). 0 when written; bad input throws ConfigError,
// nothing written.
CommandAction DeclareImportLabCommand(CLI::App* app);

// `triaxcal batch <jobs.json> --out <dir> [--quiet]`: runs, sweeps and calibrations one after
// another (calibrate/study/batch.h), resumable. 0 when every job completed, 1 otherwise, 130 when
// stopped by Ctrl-C.
CommandAction DeclareBatchCommand(CLI::App* app);

// `triaxcal bench [--threads N] [--steps N] ...`: times the DEM kernel on the paper-size sample
// (calibrate/commands/bench_command.cpp).
CommandAction DeclareBenchCommand(CLI::App* app);

}  // namespace triaxcal::calibrate
