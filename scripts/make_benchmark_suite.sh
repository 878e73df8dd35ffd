#!/usr/bin/env bash
# Regenerates the benchmark suite scenes/benchmark/: eight initial states made by 1-5
# grasp-and-drops of the benchmark scene's flat cloth with recorded seeds (paper §4.1), and the
# scene's calibration. The stored states are fixed configurations, as the paper's eight are: they
# were made on 2026-12-16 and are kept when the simulator changes (docs/benchmark.md); only the
# calibration, which belongs to the simulator, is remade then (--calibration-only).
# Usage: bash scripts/make_benchmark_suite.sh [clothloop binary] [--calibration-only]
set -euo pipefail
cd "$(dirname "$0")/.."
exe=${1:-build/app/clothloop}
suite=scenes/benchmark
if [[ "${2:-}" == "--calibration-only" ]]; then
  "$exe" -q calibrate --scene "$suite/scene.yaml"
  exit 0
fi
# experiment: drops seed
experiments=("1 1 101" "2 2 102" "3 3 103" "4 4 104" "5 5 105" "6 2 106" "7 3 107" "8 4 108")
for e in "${experiments[@]}"; do
  read -r n drops seed <<<"$e"
  "$exe" -q crumple --scene "$suite/scene.yaml" --drops "$drops" --seed "$seed" --out "$suite/exp$n.ply"
  echo "exp$n: $drops drops, seed $seed"
done
"$exe" -q calibrate --scene "$suite/scene.yaml"
