#!/usr/bin/env bash
# Installs what clothloop needs (Debian 12 packages only; idempotent) and builds it in Release.
# Usage: bash scripts/setup.sh [build-dir]      (default: build)
# With CLOTHLOOP_FUZZ=ON in the environment it also installs clang and its libFuzzer runtime and
# builds only the fuzz targets with clang in build-dir (scripts/fuzz.sh does this).
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${1:-build}

packages=(cmake g++ make pkg-config
          libbullet-dev libeigen3-dev libopencv-dev libosmesa6-dev libyaml-cpp-dev
          libpng-dev libtiff-dev libx264-dev
          nlohmann-json3-dev libcli11-dev libspdlog-dev libfmt-dev
          libgtest-dev googletest libbenchmark-dev gnuplot-nox libqhull-dev
          libhdf5-dev python3-h5py  # recorded episodes (--record) and their h5py test
          pybind11-dev python3-dev python3-numpy python3-pytest)  # the last four: the Python module
fuzz=${CLOTHLOOP_FUZZ:-OFF}
[ "$fuzz" = ON ] && packages+=(clang libclang-rt-14-dev)
# With CLOTHLOOP_SLURM=ON (scripts/test.sh sets it) also Slurm and munge, for the `slurm` test's
# private local cluster (scripts/local_slurm.sh; ~30 s to install). Not for plain runs: on a
# systemd machine the packages enable their services.
[ "${CLOTHLOOP_SLURM:-OFF}" = ON ] && packages+=(slurmctld slurmd slurm-client munge)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "clothloop setup: installing ${missing[*]}"
  if [ "$(id -u)" -ne 0 ]; then sudo=sudo; else sudo=; fi
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${missing[@]}" >/dev/null
fi

if [ "$fuzz" = ON ]; then
  CXX=clang++ cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCLOTHLOOP_FUZZ=ON \
    -DCLOTHLOOP_TESTS=OFF -DCLOTHLOOP_BENCH=OFF >/dev/null
  cmake --build "$build_dir" -j"$(nproc)" --target fuzz_targets
  exit 0
fi
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build_dir" -j"$(nproc)"
