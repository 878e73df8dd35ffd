#!/usr/bin/env bash
# Sets up, builds, and runs the test suite (all but the tests labelled `long`: minutes each;
# run those with `ctest --test-dir build -L long`, docs/ci.md).
set -euo pipefail
cd "$(dirname "$0")/.."
# The Slurm test (label slurm) runs a local cluster; CLOTHLOOP_SLURM=OFF skips installing it.
CLOTHLOOP_SLURM=${CLOTHLOOP_SLURM:-ON} bash scripts/setup.sh build
status=0
ctest --test-dir build --output-on-failure -j"$(nproc)" -LE long "$@" || status=$?
# ctest counts every test whose output holds gtest's "[  SKIPPED ]" as skipped, also the tests of
# a fixture whose set-up failed (tests/CMakeLists.txt). A test may skip only when it says why
# with the marker CLOTHLOOP_TEST_SKIPPED; any other skip fails the run.
awk '/^[0-9]+\/[0-9]+ Testing: / { name = $3; marker = 0 }
     /CLOTHLOOP_TEST_SKIPPED/ { marker = 1 }
     /^Skip regular expression found/ { if (!marker) { print "test.sh: skipped without saying why: " name; bad = 1 } }
     END { exit bad }' build/Testing/Temporary/LastTest.log || status=1
exit "$status"
