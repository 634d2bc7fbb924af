// Tests of the triaxcal command line's help and version, through the real executable: every
// subcommand answers --help (and `triaxcal help <command>`) with its options on stdout, exit 0,
// without running anything; --version prints the project's version.
#include <catch2/catch.hpp>
#include <string>

#include "tests/calibrate/test_support.h"

namespace triaxcal::calibrate {
namespace {

using testing::Outcome;
using testing::RunTriaxcal;
using testing::TempDir;

TEST_CASE("triaxcal: every subcommand's --help, help <command> and --version",
          "[calibrate][help]") {
  TempDir dir("help");
  for (const char* command : {"run", "sweep", "calibrate", "predict", "batch", "bench"}) {
    INFO(command);
    // Even beside other arguments, and with a job that does not exist: nothing runs.
    Outcome o = RunTriaxcal(dir, std::string(command) + " no_such_job.json --help");
    CHECK(o.exit_code == 0);
    CHECK(o.out.find(std::string("usage: triaxcal ") + command) == 0);
    CHECK(o.err.empty());
    const Outcome again = RunTriaxcal(dir, std::string("help ") + command);
    CHECK(again.exit_code == 0);
    CHECK(again.out == o.out);
    // The overall usage lists the command.
    CHECK(RunTriaxcal(dir, "--help").out.find(std::string("  ") + command + " ") !=
          std::string::npos);
  }
  Outcome o = RunTriaxcal(dir, "bench --help");
  CHECK(o.out.find("--rolling-friction X") != std::string::npos);
  o = RunTriaxcal(dir, "--version");
  CHECK(o.exit_code == 0);
  CHECK(o.out == std::string("triaxcal ") + TRIAXCAL_TEST_VERSION + "\n");
  o = RunTriaxcal(dir, "help nonsense");
  CHECK(o.exit_code == 2);
  CHECK(o.err.find("triaxcal help: unknown command 'nonsense'") == 0);
}

}  // namespace
}  // namespace triaxcal::calibrate
