#!/usr/bin/env bash
# Sets up, builds, and runs the main job on the embedded default scene (results in out/run).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh build
./build/app/clothloop run --out out/run "$@"
