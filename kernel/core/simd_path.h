// Which implementation of the kernel's hand-vectorized loops runs. The AVX path (packed-row
// gathers, in-register transposes, 4-particle updates, and the force pass's `omp simd` loops
// compiled for AVX2) needs AVX2 and FMA, which every x86-64 CPU since 2013 has. Its functions
// carry TRIAXCAL_AVX_FUNCTION (compiled for AVX2 and FMA whatever the build's -march), so a
// portable build has them too and takes them only where the CPU has both, checked once at run
// time. The portable path is plain C++ (SSE2 on x86-64) for every other CPU and target. Both
// compute the same numbers bit for bit; tests/kernel/contact_paths_test.cpp and
// leapfrog_update_test.cpp run both and compare them.
//
// TRIAXCAL_SIMD in the environment picks the path: unset, empty or "auto" the fastest the CPU
// has; "portable" the portable path (for comparisons and tests); "avx2-fma" the AVX path, an
// error where the CPU lacks it.
#pragma once

#if (defined(__x86_64__) || defined(__i386__)) && (defined(__GNUC__) || defined(__clang__))
// The compiler can build the AVX path into any x86 binary: it is compiled in.
#define TRIAXCAL_HAVE_AVX_PATH 1
#define TRIAXCAL_AVX_FUNCTION __attribute__((target("avx2,fma")))
#endif

namespace triaxcal::kernel {

enum class SimdPath { kPortable, kAvx };

// Whether this binary has the AVX path and this CPU (and its operating system) can run it.
bool CpuRunsAvxPath();

// The path TRIAXCAL_SIMD's value asks for (null: unset), on this CPU. Throws ConfigError naming
// TRIAXCAL_SIMD for a value other than those above, or "avx2-fma" where the CPU cannot run it.
SimdPath SimdPathFromSetting(const char* setting);

// The path this process's kernel loops take: SimdPathFromSetting(TRIAXCAL_SIMD), decided at the
// first call (the triaxcal command calls it before anything else, so a bad value fails there).
SimdPath FastestSimdPath();

// A path's name as outputs record it: "avx2-fma" or "portable".
const char* SimdPathName(SimdPath path);

// The name of the path this process's kernel loops take (FastestSimdPath()).
const char* SimdPathName();

}  // namespace triaxcal::kernel
