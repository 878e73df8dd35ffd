#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan, CLOTHLOOP_FUZZ=ON) in build-fuzz and runs
# each for SECONDS (default 30) from a copy of its seed corpus, with its dictionary. A crash,
# timeout, leak or out-of-memory stops the run with the failing input in build-fuzz/findings/;
# add it to fuzz/regression/<target>/ once fixed (docs/ci.md).
# Usage: bash scripts/fuzz.sh [SECONDS] [target...]
# FUZZ_TIMEOUT (default 5 s) is the wall time one input may take before it counts as a hang;
# raise it on a loaded machine, where a starved process can stall for seconds.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-30}
shift || true
CLOTHLOOP_FUZZ=ON bash scripts/setup.sh build-fuzz
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(scene camera calibration state_ply state_obj state_txt constraints depth_image)
declare -A dict=([scene]=yaml [camera]=yaml [calibration]=json [state_ply]=ply [state_obj]=text [state_txt]=text
                 [constraints]=text [depth_image]=)
mkdir -p build-fuzz/findings
export ASAN_OPTIONS="detect_leaks=1:allocator_may_return_null=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
for t in "${targets[@]}"; do
  work=build-fuzz/corpus/$t
  mkdir -p "$work"
  cp -n fuzz/corpus/"$t"/* fuzz/regression/"$t"/* "$work"/ 2>/dev/null || true
  options=(-max_total_time="$seconds" -timeout="${FUZZ_TIMEOUT:-5}" -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1
           -artifact_prefix=build-fuzz/findings/"$t"-)
  [ -n "${dict[$t]}" ] && options+=(-dict=fuzz/dict/"${dict[$t]}".dict)
  echo "fuzz: $t for ${seconds} s"
  log=build-fuzz/fuzz_"$t".log
  if ! build-fuzz/fuzz/fuzz_"$t" "${options[@]}" "$work" >"$log" 2>&1; then
    tail -n 40 "$log"
    echo "fuzz: $t found a failure (input in build-fuzz/findings/, log $log)"
    exit 1
  fi
  grep -E "^(Done|stat::number_of_executed_units|stat::peak_rss_mb)" "$log" || true
done
