// The choice of the kernel loops' implementation at run time (kernel/core/simd_path.h): a
// portable build takes the AVX path on a CPU that has AVX2 and FMA, TRIAXCAL_SIMD overrides it,
// and a bad value is a ConfigError that names the variable.
#include "kernel/core/simd_path.h"

#include <catch2/catch.hpp>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "kernel/core/error.h"

using namespace triaxcal::kernel;

namespace {

// Whether /proc/cpuinfo's flags list `flag` (false where there is no such file).
bool CpuInfoHasFlag(const std::string& flag) {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("flags", 0) != 0) continue;
    std::istringstream words(line.substr(line.find(':') + 1));
    std::string word;
    while (words >> word) {
      if (word == flag) return true;
    }
    return false;
  }
  return false;
}

std::string MessageOf(const char* setting) {
  try {
    SimdPathFromSetting(setting);
  } catch (const triaxcal::ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("the kernel takes the AVX path where the CPU has AVX2 and FMA, whatever the build",
          "[kernel]") {
#if defined(__x86_64__) && defined(__linux__)
  // The operating system's own reading of the CPU, independent of the compiler's check.
  CHECK(CpuRunsAvxPath() == (CpuInfoHasFlag("avx2") && CpuInfoHasFlag("fma")));
#endif
  const SimdPath best = CpuRunsAvxPath() ? SimdPath::kAvx : SimdPath::kPortable;
  CHECK(SimdPathFromSetting(nullptr) == best);
  CHECK(SimdPathFromSetting("") == best);
  CHECK(SimdPathFromSetting("auto") == best);
  CHECK(SimdPathFromSetting("portable") == SimdPath::kPortable);
  if (std::getenv("TRIAXCAL_SIMD") == nullptr) CHECK(FastestSimdPath() == best);
  CHECK(std::string(SimdPathName()) == SimdPathName(FastestSimdPath()));
  CHECK(std::string(SimdPathName(SimdPath::kAvx)) == "avx2-fma");
  CHECK(std::string(SimdPathName(SimdPath::kPortable)) == "portable");
}

TEST_CASE("TRIAXCAL_SIMD: avx2-fma where the CPU has it, a named error for anything else",
          "[kernel]") {
  if (CpuRunsAvxPath()) {
    CHECK(SimdPathFromSetting("avx2-fma") == SimdPath::kAvx);
  } else {
    CHECK(MessageOf("avx2-fma").find("TRIAXCAL_SIMD = avx2-fma: ") == 0);
  }
  CHECK(MessageOf("avx512") == "TRIAXCAL_SIMD = avx512: must be auto, portable or avx2-fma");
  CHECK(MessageOf("Portable").find("TRIAXCAL_SIMD = Portable: ") == 0);
}
