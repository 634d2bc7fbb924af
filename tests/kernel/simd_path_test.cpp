// The choice of the kernel loops' implementation at run time (kernel/core/simd_path.h): a
// portable build takes the AVX-512 or the AVX path on a CPU that has the instructions,
// TRIAXCAL_SIMD overrides it, and a bad value is a ConfigError that names the variable.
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

TEST_CASE("the kernel takes the fastest AVX path the CPU has, whatever the build", "[kernel]") {
#if defined(__x86_64__) && defined(__linux__)
  // The operating system's own reading of the CPU, independent of the compiler's check.
  const bool avx = CpuInfoHasFlag("avx2") && CpuInfoHasFlag("fma");
  CHECK(CpuRuns(SimdPath::kAvx) == avx);
  bool avx512 = avx;
  for (const char* flag : {"avx512f", "avx512dq", "avx512cd", "avx512bw", "avx512vl"}) {
    avx512 = avx512 && CpuInfoHasFlag(flag);
  }
  CHECK(CpuRuns(SimdPath::kAvx512) == avx512);
#endif
  CHECK(CpuRuns(SimdPath::kPortable));
  const SimdPath best = CpuRuns(SimdPath::kAvx512) ? SimdPath::kAvx512
                        : CpuRuns(SimdPath::kAvx)  ? SimdPath::kAvx
                                                   : SimdPath::kPortable;
  CHECK(SimdPathFromSetting(nullptr) == best);
  CHECK(SimdPathFromSetting("") == best);
  CHECK(SimdPathFromSetting("auto") == best);
  CHECK(SimdPathFromSetting("portable") == SimdPath::kPortable);
  if (std::getenv("TRIAXCAL_SIMD") == nullptr) CHECK(FastestSimdPath() == best);
  CHECK(std::string(SimdPathName()) == SimdPathName(FastestSimdPath()));
  CHECK(std::string(SimdPathName(SimdPath::kPortable)) == "portable");
  CHECK(std::string(SimdPathName(SimdPath::kAvx)) == "avx2-fma");
  CHECK(std::string(SimdPathName(SimdPath::kAvx512)) == "avx512");
}

TEST_CASE("TRIAXCAL_SIMD: a path the CPU has, a named error for anything else", "[kernel]") {
  for (const SimdPath path : {SimdPath::kAvx, SimdPath::kAvx512}) {
    const std::string name = SimdPathName(path);
    INFO(name);
    if (CpuRuns(path)) {
      CHECK(SimdPathFromSetting(name.c_str()) == path);
    } else {
      CHECK(MessageOf(name.c_str()) ==
            "TRIAXCAL_SIMD = " + name + ": this CPU or build cannot run it; use auto or portable");
    }
  }
  CHECK(MessageOf("sse4") == "TRIAXCAL_SIMD = sse4: must be auto, portable, avx2-fma or avx512");
  CHECK(MessageOf("Portable").find("TRIAXCAL_SIMD = Portable: ") == 0);
}
