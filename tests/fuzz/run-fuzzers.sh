#!/usr/bin/env bash
# Builds the libFuzzer targets (clang) if needed and runs each for a set time,
# one after the other, then prints executions, coverage and findings per
# target.
#
#   tests/fuzz/run-fuzzers.sh [seconds-per-target] [target ...]
#
# Default 60 s per target, all targets. Environment:
#   EDGECARVE_FUZZ_BUILD_DIR  build tree (default <repo>/build-fuzz)
#   EDGECARVE_FUZZ_JOBS       build parallelism (default 2)
#   EDGECARVE_FUZZ_NO_BUILD   set to 1 to run already built targets as they are
#   CC / CXX                  compilers for a fresh tree (default clang-14 / clang++-14)
# The seed corpus (tests/fuzz/corpus/<target>) is only read; inputs the
# fuzzer finds go to <build>/fuzz-corpus/<target>, crashes to
# <build>/fuzz-artifacts/<target>/. A crash input belongs in
# tests/fuzz/regressions/<target>/ once the bug is fixed.
# Exit status: 0 when no target found anything, 1 otherwise.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
build="${EDGECARVE_FUZZ_BUILD_DIR:-$repo/build-fuzz}"
jobs="${EDGECARVE_FUZZ_JOBS:-2}"
seconds="${1:-60}"
shift || true
all_targets=(oxts timestamps key_value ply nmea gpsd candump dbc can_decode config request)
if [[ $# -gt 0 ]]; then targets=("$@"); else targets=("${all_targets[@]}"); fi

if ! [[ "$seconds" =~ ^[0-9]+$ ]] || [[ "$seconds" -lt 1 ]]; then
  echo "usage: $0 [seconds-per-target] [target ...]  (targets: ${all_targets[*]})" >&2
  exit 2
fi

if [[ "${EDGECARVE_FUZZ_NO_BUILD:-0}" != 1 ]]; then
  if [[ ! -f "$build/CMakeCache.txt" ]]; then
    cmake -S "$repo" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DCMAKE_C_COMPILER="${CC:-clang-14}" -DCMAKE_CXX_COMPILER="${CXX:-clang++-14}" \
      -DEDGECARVE_FUZZ_ENABLED=ON -DEDGECARVE_TESTS_ENABLED=OFF \
      -DEDGECARVE_BENCHMARKS_ENABLED=OFF
  fi
  cmake --build "$build" -j "$jobs" --target "${targets[@]/#/fuzz_}"
fi

report=()
found=0
for t in "${targets[@]}"; do
  corpus="$build/fuzz-corpus/$t"
  artifacts="$build/fuzz-artifacts/$t/"
  log="$build/fuzz-logs/$t.log"
  mkdir -p "$corpus" "$artifacts" "$(dirname "$log")"
  echo "== fuzz_$t for ${seconds}s (log $log)"
  status=0
  # -timeout: one input taking 10 s is a hang; -rss_limit_mb bounds memory
  # blow-ups (a count field promising gigabytes must not be trusted).
  "$build/fuzz/fuzz_$t" -max_total_time="$seconds" -print_final_stats=1 -timeout=10 \
    -rss_limit_mb=2048 -artifact_prefix="$artifacts" "$corpus" "$here/corpus/$t" \
    >"$log" 2>&1 || status=$?
  execs="$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)"
  rate="$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)"
  cov="$(grep -oE 'cov: [0-9]+ ft: [0-9]+' "$log" | tail -1)"
  crashes="$(find "$artifacts" -type f | wc -l)"
  if [[ $status -ne 0 || $crashes -gt 0 ]]; then
    found=1
    grep -m1 -E 'ERROR:|terminate called|runtime error' "$log" || true
  fi
  report+=("$(printf '%-11s execs %-10s exec/s %-7s %-22s exit %d, %d artifact(s)' \
    "$t" "${execs:-?}" "${rate:-?}" "${cov:-cov ?}" "$status" "$crashes")")
done

echo
echo "== summary (${seconds}s per target)"
printf '%s\n' "${report[@]}"
exit "$found"
