// Entry points of the triaxcal subcommands. Each takes the arguments after the subcommand's
// name and returns the process exit code; bad input throws ConfigError (exit 2 in main).
#pragma once

#include <string>
#include <vector>

namespace triaxcal::calibrate {

struct CalibrationJob;

int RunBenchCommand(const std::vector<std::string>& args);

// `triaxcal run <test.json> --out <dir> [--threads N] [--quiet]`: the triaxial tests of a job
// file (calibrate/job/config.h), outputs as in calibrate/output/run_outputs.h. Returns 0 when every
// run completed, 1 when one failed physically, 130 when stopped by Ctrl-C.
int RunRunCommand(const std::vector<std::string>& args);

// `triaxcal sweep <sweep.json> --out <dir> [--workers N] [--threads N] [--quiet]`: a parameter
// sweep (calibrate/study/sweep.h), resumable. Returns 0 when every point completed, 1 when a point
// failed physically, 130 when stopped by Ctrl-C.
int RunSweepCommand(const std::vector<std::string>& args);

// `triaxcal calibrate <job.json> --out <dir> [--threads N] [--quiet]`: fits DEM micro-parameters
// to lab or synthetic twin curves (calibrate/fit/calibration.h), resumable from its journal.
// Returns 0 when it finished, 1 when every evaluation failed, 130 when stopped by Ctrl-C.
int RunCalibrateCommand(const std::vector<std::string>& args);

// What `calibrate` does with its parsed job, for it and `predict`: refuses an --out that is not
// empty and holds no journal of this job, writes resolved.json, runs (or resumes) the
// calibration and writes its outputs. `command` names the subcommand in messages, `job_label`
// the job in the first log line. Returns the exit code.
int CalibrateInto(const std::string& command, const CalibrationJob& job,
                  const std::string& job_label, const std::string& out, int threads, bool quiet);

// `triaxcal predict <calibration-dir> <lab test .json>... --out <dir> [--density NAME]
// [--threads N] [--quiet]`: the calibrated parameters run on other lab tests
// (calibrate/commands/predict_command.cpp). Returns 0 when every test ran, 1 when one failed.
int RunPredictCommand(const std::vector<std::string>& args);

// `triaxcal import-lab <file.csv> --out <dir> --test-id ID --drainage drained|undrained
// --confining-kPa P --map axial_strain_pct=<column> --map deviator_kPa=<column> ...`: a user's
// own lab test converted to the triaxcal-lab-test/1 format (calibrate/lab/lab_import.h,
// calibrate/commands/import_lab_command.cpp). Returns 0 when written; bad input throws
// ConfigError, nothing written.
int RunImportLabCommand(const std::vector<std::string>& args);

// `triaxcal batch <jobs.json> --out <dir> [--quiet]`: runs, sweeps and calibrations one after
// another (calibrate/study/batch.h), resumable. Returns 0 when every job completed, 1 otherwise,
// 130 when stopped by Ctrl-C.
int RunBatchCommand(const std::vector<std::string>& args);

}  // namespace triaxcal::calibrate
