// Which implementation of the kernel's hand-vectorized loops runs. The AVX path (packed-row
// gathers, in-register transposes, 4-particle updates, and the force pass's `omp simd` loops
// compiled for AVX2) needs AVX2 and FMA, which every x86-64 CPU since 2013 has. The AVX-512
// path is the AVX path with the force pass's loops compiled for AVX-512 (eight pairs a vector,
// not four); the rest is written for 256-bit registers and stays as it is. Their functions carry
// TRIAXCAL_AVX_FUNCTION or TRIAXCAL_AVX512_FUNCTION (compiled for those instruction sets
// whatever the build's -march), so a portable build has them too and takes them only where the
// CPU has the instructions, checked once at run time. The portable path is plain C++ (SSE2 on
// x86-64) for every other CPU and target. All compute the same numbers bit for bit;
// tests/kernel/contact_paths_test.cpp and leapfrog_update_test.cpp run them and compare.
//
// TRIAXCAL_SIMD in the environment picks the path: unset, empty or "auto" the fastest the CPU
// has; "portable", "avx2-fma" or "avx512" that path (an error where the CPU lacks it).
#pragma once

#if (defined(__x86_64__) || defined(__i386__)) && (defined(__GNUC__) || defined(__clang__))
// The compiler can build the AVX paths into any x86 binary: they are compiled in.
#define TRIAXCAL_HAVE_AVX_PATH 1
#define TRIAXCAL_AVX_FUNCTION __attribute__((target("avx2,fma")))
// AVX-512 as every AVX-512 CPU since 2017 has it (x86-64-v4's set), with AVX2 and FMA.
#define TRIAXCAL_AVX512_FUNCTION \
  __attribute__((target("avx2,fma,avx512f,avx512dq,avx512cd,avx512bw,avx512vl")))
#endif

namespace triaxcal::kernel {

enum class SimdPath { kPortable, kAvx, kAvx512 };

// Whether `path` takes the code written with AVX2 intrinsics (pack, gather, scatter, update,
// candidate scan): the AVX and the AVX-512 path.
inline bool UsesAvxIntrinsics(SimdPath path) { return path != SimdPath::kPortable; }

// Whether this binary has `path` and this CPU (and its operating system) can run it.
bool CpuRuns(SimdPath path);

// The path TRIAXCAL_SIMD's value asks for (null: unset), on this CPU. Throws ConfigError naming
// TRIAXCAL_SIMD for a value other than those above, or a path the CPU cannot run.
SimdPath SimdPathFromSetting(const char* setting);

// The path this process's kernel loops take: SimdPathFromSetting(TRIAXCAL_SIMD), decided at the
// first call (the triaxcal command calls it before anything else, so a bad value fails there).
SimdPath FastestSimdPath();

// A path's name as outputs record it and TRIAXCAL_SIMD takes it: "portable", "avx2-fma" or
// "avx512".
const char* SimdPathName(SimdPath path);

// The name of the path this process's kernel loops take (FastestSimdPath()).
const char* SimdPathName();

}  // namespace triaxcal::kernel
