// Entry points of the triaxcal subcommands. Each takes the arguments after the subcommand's
// name and returns the process exit code; bad input throws ConfigError (exit 2 in main).
#pragma once

#include <string>
#include <vector>

namespace triaxcal::calibrate {

int RunBenchCommand(const std::vector<std::string>& args);

}  // namespace triaxcal::calibrate
