#include "calibrate/output/build_info.h"

#include "calibrate/distributed/ranks.h"
#include "calibrate/output/build_config.h"
#include "kernel/core/simd_path.h"

namespace triaxcal::calibrate {

BuildInfo CurrentBuild() {
  BuildInfo info;
  info.version = TRIAXCAL_BUILD_VERSION;
  info.compiler = TRIAXCAL_BUILD_COMPILER;
  info.build_type = TRIAXCAL_BUILD_TYPE;
  info.march_native = TRIAXCAL_NATIVE != 0;
  info.sanitizers = TRIAXCAL_SANITIZE != 0;
  // Asked, not derived from the build flags: a binary may choose its path at run time.
  info.simd_path = kernel::SimdPathName();
  info.mpi = distributed::BuiltWithMpi();
  return info;
}

nlohmann::ordered_json BuildInfoJson() {
  const BuildInfo info = CurrentBuild();
  return {{"version", info.version},
          {"compiler", info.compiler},
          {"build_type", info.build_type},
          {"march_native", info.march_native},
          {"sanitizers", info.sanitizers},
          {"simd_path", info.simd_path},
          {"mpi", info.mpi}};
}

std::string BuildInfoLine() {
  const BuildInfo info = CurrentBuild();
  std::string line =
      info.compiler + ", " + (info.build_type.empty() ? "no build type" : info.build_type);
  line += info.march_native ? ", -march=native" : ", portable (no -march=native)";
  if (info.sanitizers) line += ", sanitizers";
  line += ", SIMD path " + info.simd_path;
  return line + (info.mpi ? ", MPI" : ", without MPI");
}

}  // namespace triaxcal::calibrate
