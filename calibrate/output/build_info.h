// Which build of triaxcal wrote an output: its version, compiler, build type, whether it was
// tuned for the building machine (-march=native) and which SIMD path the kernel loops take.
// `triaxcal --version` prints it and every result file records it (summary.json,
// calibration.json, sweep_summary.json, a batch's <job>.status.json) under kBuildInfoKey, so a
// result can be traced to the binary that produced it: the SIMD path and -march=native change
// timings, and a compiler or version change may change the numbers.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace triaxcal::calibrate {

// The key of the build object in the output files.
inline constexpr const char* kBuildInfoKey = "triaxcal";

struct BuildInfo {
  std::string version;        // the CMake project version, e.g. "0.1.0"
  std::string compiler;       // CMake's compiler id and version, e.g. "GNU 12.2.0"
  std::string build_type;     // CMAKE_BUILD_TYPE, e.g. "Release" ("" when none was set)
  bool march_native = false;  // built with -march=native (TRIAXCAL_NATIVE)
  bool sanitizers = false;    // built with AddressSanitizer and UBSan (TRIAXCAL_SANITIZE)
  std::string simd_path;      // kernel::SimdPathName(): the path this process's kernel loops take
  bool mpi = false;           // built with MPI (mpirun -np N triaxcal ...: calibrate/distributed/)
};

BuildInfo CurrentBuild();

// {"version": ..., "compiler": ..., "build_type": ..., "march_native": ..., "sanitizers": ...,
// "simd_path": ..., "mpi": ...}: the same for every run of one binary on one machine, so outputs
// that are compared byte for byte between runs stay equal.
nlohmann::ordered_json BuildInfoJson();

// One line for people: "GNU 12.2.0, Release, -march=native, SIMD path avx2-fma, MPI".
std::string BuildInfoLine();

}  // namespace triaxcal::calibrate
