#!/usr/bin/env bash
# Trains the per-motion models trj ships (models/<motion>/trj.pt) and writes their
# manifest: `trj experiment` with configs/experiments/models.json (one TRJ model per
# built-in motion, each the shipped general TRJ trained 800 steps more on that motion,
# jointly, with gradients through 4 windows; evaluated on the held-out validation and
# test bodies), the general model evaluated on the same test sequences for comparison,
# then the slim models (trj export-model), their metrics in models/per-motion/ and
# models/manifest.json (scripts/write-model-manifest.sh). Needs the general model
# (scripts/train-general.sh). About 60 minutes on 2 cores; a run that was stopped
# resumes where it stopped (finished trainings are kept).
# Usage: scripts/train-models.sh [--threads N]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$here/scripts/build.sh"
cd "$here"
trj="${TRJ_BUILD_DIR:-$here/build}/trj"
threads=2
if [ "${1:-}" = "--threads" ]; then threads="$2"; fi
"$trj" --threads "$threads" experiment --config configs/experiments/models.json
"$trj" --threads "$threads" eval --dataset runs/models/data --checkpoint models/general/trj.pt \
  --out runs/models/results-general --overwrite
for m in walk run jump jumping_jacks punch hop dance; do
  mkdir -p "models/$m"
  "$trj" export-model --checkpoint "runs/models/motion-trj-$m/checkpoints/best.pt" --out "models/$m/trj.pt" --overwrite
done
mkdir -p models/per-motion
cp runs/models/results/metrics.md models/per-motion/metrics.md
cp runs/models/results/metrics.csv models/per-motion/metrics.csv
cp runs/models/results-general/metrics.csv models/per-motion/general.csv
bash scripts/write-model-manifest.sh
"$trj" models
