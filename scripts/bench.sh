#!/usr/bin/env bash
# trj's speed figures side by side with the PyTorch peers, in one invocation on this
# machine: installs what is missing (trj's packages and Debian's python3-torch, numpy
# and scipy for the peers), builds trj and its benchmarks, then runs benchmarks/bench.py
# (retarget frames/s against ../shared/bench/peer_trj_forward.py at 1 and all threads,
# the matmul limit, the training step against benchmarks/peer/train_step.py, memory at
# 300 and 3,000 frames, a new mesh's latency, batch retargeting). Prints one table;
# raw results go to benchmarks/results/. About 15 minutes on 2 cores; run it on an
# otherwise idle machine (the table says how busy the machine was).
# Usage: scripts/bench.sh [bench.py options: --mesh OBJ --frames N --only SECTIONS --quick ...]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$here/scripts/setup.sh" python3-torch python3-numpy python3-scipy
build="${TRJ_BUILD_DIR:-$here/build}"
bash "$here/scripts/build.sh"
if [ ! -x "$build/benchmarks/train_step_timing" ]; then
  # A build folder configured without the benchmarks (CI's): add them.
  cmake -S "$here" -B "$build" -DTRJ_BUILD_BENCHMARKS=ON >/dev/null
  cmake --build "$build" -j "${TRJ_JOBS:-$(nproc)}" --target train_step_timing
fi
exec /usr/bin/python3 "$here/benchmarks/bench.py" --trj "$build/trj" "$@"
