#!/usr/bin/env bash
# The test command: bootstrap, then configure, build (warnings are errors) and run the
# whole ctest suite under the release preset and under the asan preset
# (AddressSanitizer + UndefinedBehaviorSanitizer), then the fuzz preset: clang-14 builds the
# configuration loader's libFuzzer target and runs it for 60 s (its ctest preset selects
# the label fuzz).
# Usage: scripts/test.sh [PRESET ...]   (default: release asan fuzz)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
scripts/bootstrap.sh

presets=("$@")
[ ${#presets[@]} -gt 0 ] || presets=(release asan fuzz)
jobs=$(nproc 2>/dev/null || echo 2)
for preset in "${presets[@]}"; do
  echo "== $preset: configure and build"
  cmake --preset "$preset" -DAPFSIM_WERROR=ON >/dev/null
  cmake --build --preset "$preset" -j "$jobs"
  echo "== $preset: ctest"
  ctest --preset "$preset" -j "$jobs" --output-on-failure
done
