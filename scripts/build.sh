#!/usr/bin/env bash
# Installs missing packages, then configures and builds trj (all targets) in build/.
# Usage: scripts/build.sh [extra cmake -D options]
# TRJ_BENCHMARKS=OFF leaves the benchmarks out of a new build folder (CI does, to
# keep a clean build plus the suite well under 30 minutes on 2 cores).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$here/scripts/setup.sh"
build="${TRJ_BUILD_DIR:-$here/build}"
jobs="${TRJ_JOBS:-$(nproc)}"
if [ ! -f "$build/build.ninja" ]; then
  cmake -S "$here" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DTRJ_BUILD_BENCHMARKS="${TRJ_BENCHMARKS:-ON}" "$@" >/dev/null
fi
cmake --build "$build" -j "$jobs"
