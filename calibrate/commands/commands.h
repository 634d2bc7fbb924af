// Entry points of the triaxcal subcommands. Each takes the arguments after the subcommand's
// name and returns the process exit code; bad input throws ConfigError (exit 2 in main).
#pragma once

#include <string>
#include <vector>

namespace triaxcal::calibrate {

int RunBenchCommand(const std::vector<std::string>& args);

// `triaxcal run <test.json> --out <dir> [--threads N] [--quiet]`: the triaxial tests of a job
// file (calibrate/config.h), outputs as in calibrate/run_outputs.h. Returns 0 when every run
// completed, 1 when one failed physically, 130 when stopped by Ctrl-C.
int RunRunCommand(const std::vector<std::string>& args);

}  // namespace triaxcal::calibrate
