#include "kernel/core/simd_path.h"

#include <cstdlib>
#include <string>

#include "kernel/core/error.h"

namespace triaxcal::kernel {

bool CpuRunsAvxPath() {
#if defined(TRIAXCAL_HAVE_AVX_PATH)
  // The checks include the operating system's support for the 256-bit registers (XGETBV).
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
  return false;
#endif
}

SimdPath SimdPathFromSetting(const char* setting) {
  const std::string value = setting == nullptr ? "" : setting;
  if (value.empty() || value == "auto") {
    return CpuRunsAvxPath() ? SimdPath::kAvx : SimdPath::kPortable;
  }
  if (value == "portable") return SimdPath::kPortable;
  if (value == "avx2-fma") {
    if (!CpuRunsAvxPath()) {
      throw ConfigError(
          "TRIAXCAL_SIMD = avx2-fma: this CPU or build has no AVX2 and FMA; use auto or portable");
    }
    return SimdPath::kAvx;
  }
  throw ConfigError("TRIAXCAL_SIMD = " + value + ": must be auto, portable or avx2-fma");
}

SimdPath FastestSimdPath() {
  static const SimdPath path = SimdPathFromSetting(std::getenv("TRIAXCAL_SIMD"));
  return path;
}

const char* SimdPathName(SimdPath path) { return path == SimdPath::kAvx ? "avx2-fma" : "portable"; }

const char* SimdPathName() { return SimdPathName(FastestSimdPath()); }

}  // namespace triaxcal::kernel
