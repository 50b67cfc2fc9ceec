#!/usr/bin/env bash
# Trains the general model that trj ships in models/general/ and that the main job
# and `trj retarget` (with no --checkpoint) use: `trj experiment` with
# configs/experiments/general.json (the dataset of configs/dataset-general.json;
# NJF(M_t) with the bone_blend head, 30,000 steps; TRJ as that posing network plus a
# residual trained 3,000 steps; the paper's MLP f_P for comparison, 30,000 steps and
# 30,000 more with a fresh Adam; on two threads as the shipped models were: results
# depend a little on the thread count), its evaluation by evaluation set on held-out
# bodies, then the slim models (trj export-model) and their metrics copied into
# models/general/. About 150 minutes on 2 cores.
# Usage: scripts/train-general.sh [--threads N]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$here/scripts/build.sh"
cd "$here"
trj="${TRJ_BUILD_DIR:-$here/build}/trj"
threads=2
if [ "${1:-}" = "--threads" ]; then threads="$2"; fi
"$trj" --threads "$threads" experiment --config configs/experiments/general.json
mkdir -p models/general
"$trj" export-model --checkpoint runs/general/general-trj/checkpoints/best.pt --out models/general/trj.pt --overwrite
"$trj" export-model --checkpoint runs/general/general-njf/checkpoints/best.pt --out models/general/njf.pt --overwrite
"$trj" export-model --checkpoint runs/general/general-paper-njf-long/checkpoints/best.pt --out models/general/njf-paper.pt \
  --overwrite
cp runs/general/results/metrics.md models/general/metrics.md
cp runs/general/results/metrics.csv models/general/metrics.csv
echo "models/general/: trj.pt, njf.pt, njf-paper.pt, metrics.md (held-out bodies, by evaluation set)"
