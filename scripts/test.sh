#!/usr/bin/env bash
# Sets up, builds, and runs the test suite (all but the tests labelled `long`: minutes each;
# run those with `ctest --test-dir build -L long`, docs/ci.md).
set -euo pipefail
cd "$(dirname "$0")/.."
# The Slurm test (label slurm) runs a local cluster; CLOTHLOOP_SLURM=OFF skips installing it.
CLOTHLOOP_SLURM=${CLOTHLOOP_SLURM:-ON} bash scripts/setup.sh build
ctest --test-dir build --output-on-failure -j"$(nproc)" -LE long "$@"
