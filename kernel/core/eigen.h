// Eigen, included so that GCC 12 stays warning-free on AVX-512 machines.
//
// GCC 12's AVX-512 intrinsic headers make "undefined" vectors by initialising a variable from
// itself (`__m512d __Y = __Y;`), and -Wmaybe-uninitialized reports that wherever Eigen's AVX-512
// packet code is inlined into our functions (GCC bug 105593; GCC 13 silences it in the headers).
// Diagnostic pragmas act by source location, so including the intrinsics once with the warning
// off covers every later use of them while the rest of the project keeps the full -Wall -Wextra.
// (The build also defines EIGEN_DONT_VECTORIZE, CMakeLists.txt, so Eigen's own packet code is
// off; this guard stays for the intrinsics and for any build without that definition.)
// Include this first, before <Eigen/...> and any header that might include Eigen or the intrinsics.
#pragma once

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>
#pragma GCC diagnostic pop
#endif

#include <Eigen/Core>
