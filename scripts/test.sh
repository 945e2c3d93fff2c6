#!/usr/bin/env bash
# The test command: bootstrap, then for each preset configure and build (warnings are
# errors) and run its ctest preset: release (every test), asan (AddressSanitizer +
# UndefinedBehaviorSanitizer + LeakSanitizer on the tests labelled sanitize: every code
# path once, see tests/CMakeLists.txt), fuzz (clang-14 builds the configuration loader's
# libFuzzer target and runs it for 60 s; its ctest preset selects the label fuzz). At the
# end, even after a failure, it prints the wall time of each phase.
# Usage: scripts/test.sh [PRESET ...]   (default: release asan fuzz)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

phases=() # "NAME SECONDS", in order
# timed NAME COMMAND...: runs COMMAND, notes its wall time under NAME, returns its status
timed() {
  local name=$1 start=$SECONDS status=0
  shift
  "$@" || status=$?
  phases+=("$name $((SECONDS - start))")
  return "$status"
}
report() {
  echo "== wall time per phase"
  local phase
  for phase in "${phases[@]}"; do
    printf '  %-16s %5d s\n' "${phase% *}" "${phase##* }"
  done
  printf '  %-16s %5d s\n' total "$SECONDS"
}
trap report EXIT

timed bootstrap scripts/bootstrap.sh

presets=("$@")
[ ${#presets[@]} -gt 0 ] || presets=(release asan fuzz)
jobs=$(nproc 2>/dev/null || echo 2)
build() {
  cmake --preset "$1" -DAPFSIM_WERROR=ON >/dev/null
  cmake --build --preset "$1" -j "$jobs"
}
for preset in "${presets[@]}"; do
  echo "== $preset: configure and build"
  timed "$preset build" build "$preset"
  echo "== $preset: ctest"
  timed "$preset tests" ctest --preset "$preset" -j "$jobs" --output-on-failure
done
