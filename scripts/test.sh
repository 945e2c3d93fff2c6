#!/usr/bin/env bash
# The test command: bootstrap, then for each preset configure and build (warnings are
# errors) and run its ctest preset: release (every test), mpich (the release build against
# Debian's MPICH: the labels quick, ranks and neighbor, its files compared byte for byte
# with the release build's, which it needs: after release), asan (AddressSanitizer +
# UndefinedBehaviorSanitizer + LeakSanitizer on the tests labelled sanitize: every code
# path once, see tests/CMakeLists.txt), fuzz (clang-14 builds the configuration loader's
# libFuzzer target and runs it for 60 s; its ctest preset selects the label fuzz). At the
# end, even after a failure, it prints the wall time of each phase (the fuzz test runs beside
# the presets after the first: see below).
# ctest runs twice as many tests at once as there are cores: most tests are short MPI
# launches that wait on mpirun's start-up more than they compute (measured on 2 cores:
# 109 launch-bound tests in 52-72 s with -j2, 31-40 s with -j4, 33 s with -j6).
# Usage: scripts/test.sh [PRESET ...]   (default: release mpich asan fuzz)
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
[ ${#presets[@]} -gt 0 ] || presets=(release mpich asan fuzz)
jobs=$(nproc 2>/dev/null || echo 2)
test_jobs=$((2 * jobs))
build() {
  cmake --preset "$1" -DAPFSIM_WERROR=ON >/dev/null
  cmake --build --preset "$1" -j "$jobs"
}
# The fuzz preset's test is one libFuzzer process running a fixed 60 s on one core: with
# other presets it is built after the first and runs beside the rest (its output shown
# when it ends), not after them.
fuzz_beside=false
if [ ${#presets[@]} -gt 1 ] && printf '%s\n' "${presets[@]}" | grep -qx fuzz; then
  fuzz_beside=true
  kept=()
  for preset in "${presets[@]}"; do [ "$preset" = fuzz ] || kept+=("$preset"); done
  presets=("${kept[@]}")
fi
fuzz_log=$root/build/fuzz-tests.log
fuzz_pid=
start_fuzz() {
  echo "== fuzz: configure and build"
  timed "fuzz build" build fuzz
  echo "== fuzz: ctest, beside the next presets (output in $fuzz_log)"
  fuzz_start=$SECONDS
  { # its own wall time, from its start to its end (not to the wait for it)
    status=0
    ctest --preset fuzz --output-on-failure >"$fuzz_log" 2>&1 || status=$?
    echo $((SECONDS - fuzz_start)) >"$fuzz_log.seconds"
    exit "$status"
  } &
  fuzz_pid=$!
}
end_fuzz() {
  local status=0
  wait "$fuzz_pid" || status=$?
  fuzz_pid=
  phases+=("fuzz tests $(cat "$fuzz_log.seconds" 2>/dev/null || echo $((SECONDS - fuzz_start)))")
  echo "== fuzz: ctest (ran beside the others)"
  cat "$fuzz_log"
  return "$status"
}
trap '[ -z "$fuzz_pid" ] || kill "$fuzz_pid" 2>/dev/null; report' EXIT

for preset in "${presets[@]}"; do
  echo "== $preset: configure and build"
  timed "$preset build" build "$preset"
  echo "== $preset: ctest"
  timed "$preset tests" ctest --preset "$preset" -j "$test_jobs" --output-on-failure
  if $fuzz_beside && [ -z "$fuzz_pid" ] && [ -z "${fuzz_started:-}" ]; then
    fuzz_started=1
    start_fuzz
  fi
done
if $fuzz_beside; then
  [ -n "${fuzz_started:-}" ] || start_fuzz
  end_fuzz
fi
