// The triaxcal command reads TRIAXCAL_SIMD (kernel/core/simd_path.h) before it runs anything: a
// bad value is bad input (exit 2, the variable and its value named), not a failure deep inside
// a run.
#include <catch2/catch.hpp>
#include <cstdlib>
#include <iostream>
#include <string>

#include "kernel/core/simd_path.h"
#include "tests/calibrate/test_support.h"

namespace triaxcal::calibrate {
namespace {

using testing::Outcome;
using testing::RunTriaxcal;
using testing::TempDir;

// Sets an environment variable for the commands a test starts, and removes it again.
class ScopedEnvironment {
 public:
  ScopedEnvironment(const char* name, const char* value) : name_(name) { ::setenv(name, value, 1); }
  ~ScopedEnvironment() { ::unsetenv(name_); }
  ScopedEnvironment(const ScopedEnvironment&) = delete;
  ScopedEnvironment& operator=(const ScopedEnvironment&) = delete;

 private:
  const char* name_;
};

TEST_CASE("triaxcal: a bad TRIAXCAL_SIMD exits 2 naming it, before the command runs",
          "[calibrate]") {
  if (std::getenv("TRIAXCAL_SIMD") != nullptr) {
    std::cout << "TRIAXCAL_TEST_SKIPPED: TRIAXCAL_SIMD is set for the whole test run\n";
    return;
  }
  kernel::FastestSimdPath();  // this process decides its own path before the variable is set
  TempDir dir("simd_setting");
  {
    const ScopedEnvironment bad("TRIAXCAL_SIMD", "sse9");
    // The job does not exist: the variable is read first.
    const Outcome o = RunTriaxcal(dir, "run no_such_job.json --out " + (dir.path() / "x").string());
    CHECK(o.exit_code == 2);
    CHECK(o.err ==
          "triaxcal run: TRIAXCAL_SIMD = sse9: must be auto, portable, avx2-fma or avx512\n");
    CHECK_FALSE(std::filesystem::exists(dir.path() / "x"));
  }
  {
    const ScopedEnvironment portable("TRIAXCAL_SIMD", "portable");
    const Outcome o = RunTriaxcal(dir, "run no_such_job.json --out " + (dir.path() / "x").string());
    CHECK(o.exit_code == 2);
    CHECK(o.err.find("TRIAXCAL_SIMD") == std::string::npos);  // accepted: the job's error
  }
}

}  // namespace
}  // namespace triaxcal::calibrate
