#!/usr/bin/env bash
# Runs the whole test suite through ctest (building first if needed). CI calls exactly this.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${BUILD_DIR:-build}
[ -x "$build_dir/triaxcal_tests" ] || scripts/setup.sh >/dev/null
cmake --build "$build_dir" -j "$(nproc 2>/dev/null || echo 2)" >/dev/null
ctest --test-dir "$build_dir" --output-on-failure -j "$(nproc 2>/dev/null || echo 2)" "$@"
