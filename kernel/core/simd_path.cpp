#include "kernel/core/simd_path.h"

#include <cstdlib>
#include <string>

#include "kernel/core/error.h"

namespace triaxcal::kernel {

bool CpuRuns(SimdPath path) {
  if (path == SimdPath::kPortable) return true;
#if defined(TRIAXCAL_HAVE_AVX_PATH)
  // The checks include the operating system's support for the wide registers (XGETBV).
  __builtin_cpu_init();
  const bool avx = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  if (path == SimdPath::kAvx) return avx;
  return avx && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
         __builtin_cpu_supports("avx512cd") && __builtin_cpu_supports("avx512bw") &&
         __builtin_cpu_supports("avx512vl");
#else
  return false;
#endif
}

SimdPath SimdPathFromSetting(const char* setting) {
  const std::string value = setting == nullptr ? "" : setting;
  if (value.empty() || value == "auto") {
    for (const SimdPath path : {SimdPath::kAvx512, SimdPath::kAvx}) {
      if (CpuRuns(path)) return path;
    }
    return SimdPath::kPortable;
  }
  for (const SimdPath path : {SimdPath::kPortable, SimdPath::kAvx, SimdPath::kAvx512}) {
    if (value != SimdPathName(path)) continue;
    if (!CpuRuns(path)) {
      throw ConfigError("TRIAXCAL_SIMD = " + value +
                        ": this CPU or build cannot run it; use auto or portable");
    }
    return path;
  }
  throw ConfigError("TRIAXCAL_SIMD = " + value + ": must be auto, portable, avx2-fma or avx512");
}

SimdPath FastestSimdPath() {
  static const SimdPath path = SimdPathFromSetting(std::getenv("TRIAXCAL_SIMD"));
  return path;
}

const char* SimdPathName(SimdPath path) {
  switch (path) {
    case SimdPath::kAvx:
      return "avx2-fma";
    case SimdPath::kAvx512:
      return "avx512";
    case SimdPath::kPortable:
      break;
  }
  return "portable";
}

const char* SimdPathName() { return SimdPathName(FastestSimdPath()); }

}  // namespace triaxcal::kernel
