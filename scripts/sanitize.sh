#!/usr/bin/env bash
# Builds clothloop with AddressSanitizer + UndefinedBehaviorSanitizer (-O1, line tables) in
# build-asan and runs the test suite under it; any report fails the run (docs/ci.md).
# Usage: bash scripts/sanitize.sh [ctest arguments...]   (CI: -L sanitize, the subset it builds)
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=build-asan
# CLOTHLOOP_SANITIZE: -fsanitize=address,undefined -fno-sanitize-recover=undefined (CMakeLists.txt).
# -O1 -g1: about 45 % less compile time than RelWithDebInfo's -O2 -g (measured on app/episode.cpp,
# 34 s -> 19 s); line tables are all a sanitizer report's stack trace needs.
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
  -DCLOTHLOOP_SANITIZE=ON -DCLOTHLOOP_BENCH=OFF >/dev/null
targets=(all)
if [ "${1:-}" = -L ] && [ "${2:-}" = sanitize ]; then
  # The subset's test executables, the program they run and the fuzz replays (not app_tests).
  targets=(clothloop core_tests sim_tests render_tests perception_tests planner_tests app_input_tests episode_log_tests statistics_tests)
  for t in scene camera calibration state_ply state_obj state_txt constraints depth_image; do
    targets+=(fuzz_replay_$t)
  done
fi
cmake --build "$build_dir" -j"$(nproc)" --target "${targets[@]}"
# halt_on_error: the first report ends the test with a failure. Leak checking stays on;
# scripts/lsan.supp may name third-party libraries only, never clothloop code.
export ASAN_OPTIONS="halt_on_error=1:abort_on_error=0:detect_leaks=1:strict_string_checks=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
export LSAN_OPTIONS="suppressions=$PWD/scripts/lsan.supp:print_suppressions=0"
ctest --test-dir "$build_dir" --output-on-failure -j"$(nproc)" "$@"
