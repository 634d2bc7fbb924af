// The triaxcal command: dispatches subcommands. Each subcommand lives in its own file under
// calibrate/commands/; this file only routes and maps errors to exit codes.
//   exit 0: success; 1: a run finished but failed (physics/servo); 2: bad input (ConfigError);
//   130: stopped by Ctrl-C (run, sweep, calibrate, batch).
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "calibrate/commands/commands.h"
#include "kernel/core/error.h"

namespace {

void PrintUsage(std::FILE* out) {
  std::fprintf(out,
               "usage: triaxcal <command> [options]\n"
               "commands:\n"
               "  run        run the triaxial tests of a job file:\n"
               "             triaxcal run <test.json> --out <dir> [--threads N] [--quiet]\n"
               "  sweep      sensitivity sweep over micro-parameters, porosity, pressure:\n"
               "             triaxcal sweep <sweep.json> --out <dir> [--workers N] [--threads N]\n"
               "             [--quiet]\n"
               "  calibrate  fit DEM micro-parameters to lab (or synthetic twin) curves,\n"
               "             resumable: triaxcal calibrate <job.json> --out <dir> [--threads N]\n"
               "             [--quiet]\n"
               "  predict    run a calibration's parameters on other lab tests, scored:\n"
               "             triaxcal predict <calibration-dir> <lab.json>... --out <dir>\n"
               "             [--density NAME] [--threads N] [--quiet]\n"
               "  batch      runs, sweeps and calibrations unattended, resumable:\n"
               "             triaxcal batch <jobs.json> --out <dir> [--quiet]\n"
               "  bench      time the DEM kernel on the paper-size sample\n"
               "  help       this text\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    PrintUsage(stderr);
    return 2;
  }
  const std::string command = argv[1];
  const std::vector<std::string> args(argv + 2, argv + argc);
  try {
    if (command == "help" || command == "--help" || command == "-h") {
      PrintUsage(stdout);
      return 0;
    }
    if (command == "run") return triaxcal::calibrate::RunRunCommand(args);
    if (command == "sweep") return triaxcal::calibrate::RunSweepCommand(args);
    if (command == "calibrate") return triaxcal::calibrate::RunCalibrateCommand(args);
    if (command == "predict") return triaxcal::calibrate::RunPredictCommand(args);
    if (command == "batch") return triaxcal::calibrate::RunBatchCommand(args);
    if (command == "bench") return triaxcal::calibrate::RunBenchCommand(args);
    std::fprintf(stderr, "triaxcal: unknown command '%s'\n", command.c_str());
    PrintUsage(stderr);
    return 2;
  } catch (const triaxcal::ConfigError& e) {
    std::fprintf(stderr, "triaxcal %s: %s\n", command.c_str(), e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "triaxcal %s: error: %s\n", command.c_str(), e.what());
    return 1;
  }
}
