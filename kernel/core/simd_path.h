// Which implementation of the kernel's hand-vectorized loops runs. The AVX path (packed-row
// gathers, in-register transposes, 4-particle updates) needs AVX2 and FMA, that is a build with
// -march=native (TRIAXCAL_NATIVE, the setup script's default) on any x86-64 CPU since 2013. The
// portable path is plain C++ for every other target. Both compute the same numbers bit for bit;
// tests/kernel/contact_paths_test.cpp and leapfrog_update_test.cpp run both and compare them.
#pragma once

#if defined(__AVX2__) && defined(__FMA__)
#define TRIAXCAL_HAVE_AVX_PATH 1
#endif

namespace triaxcal::kernel {

enum class SimdPath { kPortable, kAvx };

#if defined(TRIAXCAL_HAVE_AVX_PATH)
constexpr SimdPath kFastestSimdPath = SimdPath::kAvx;
#else
constexpr SimdPath kFastestSimdPath = SimdPath::kPortable;
#endif

// The path this process's kernel loops take, as outputs record it ("avx2-fma" or "portable").
// Today the build decides it; a binary that picks its path at run time answers here too.
inline const char* SimdPathName() {
  return kFastestSimdPath == SimdPath::kAvx ? "avx2-fma" : "portable";
}

}  // namespace triaxcal::kernel
