// Skipping a test case visibly. Catch2 v2 has no SKIP; ctest marks a test "Skipped" when its
// output holds the marker below (SKIP_REGULAR_EXPRESSION in CMakeLists.txt), so a test that
// cannot run on this build shows as skipped in ctest's summary, not as passed. Run directly, the
// test binary prints the warning with the reason.
#pragma once

#include <catch2/catch.hpp>

#define TRIAXCAL_SKIP(reason)             \
  do {                                    \
    WARN("TRIAXCAL_SKIPPED: " << reason); \
    return;                               \
  } while (false)
