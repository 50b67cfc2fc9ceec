#!/usr/bin/env bash
# Writes models/manifest.json (the shipped models: file, motions, training, held-out
# metrics, size, SHA-256) from what is in models/ and the metrics tables beside it.
# scripts/train-models.sh runs it after training; it can run alone to refresh sizes
# and checksums. `trj models` reads the manifest and checks every file against it.
# Metrics: models/general/metrics.csv (the general model on its held-out test bodies,
# mean over the seven built-in motions) and models/per-motion/metrics.csv (each
# per-motion model on its motion, test bodies) with models/per-motion/general.csv
# (the general model on the same sequences).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here/models"
motions=(walk run jump jumping_jacks punch hop dance)

# "l2v jitter" of the rows of CSV $1 of method $2 ("" for any) whose category is one of
# the rest (mean, frame-weighted).
metrics() {
  local csv="$1" method="$2"; shift 2
  [ -f "$csv" ] || { echo "- -"; return; }
  awk -F, -v cats="$*" -v method="$method" 'BEGIN { n = split(cats, c, " "); for (i = 1; i <= n; i++) want[c[i]] = 1 }
    NR > 1 && ($2 in want) && (method == "" || $1 == method) { f += $4; l += $4 * $5; j += $4 * $8 }
    END { if (f > 0) printf "%.4f %.4f\n", l / f, j / f; else print "- -" }' "$csv"
}
num() { [ "$1" = "-" ] && echo null || echo "$1"; }

entry() {  # name file method categories-json description training-json l2v jitter general-l2v split
  local bytes sha
  bytes=$(stat -c %s "$2")
  sha=$(sha256sum "$2" | cut -d' ' -f1)
  printf '    {"name": "%s", "file": "%s", "method": "%s", "categories": %s,\n' "$1" "$2" "$3" "$4"
  printf '     "description": "%s",\n' "$5"
  printf '     "training": %s,\n' "$6"
  printf '     "metrics": {"split": "test", "l2v_cm": %s, "jitter_ratio": %s, "general_l2v_cm": %s},\n' \
    "$(num "$7")" "$(num "$8")" "$(num "$9")"
  printf '     "bytes": %s, "sha256": "%s"}' "$bytes" "$sha"
}

{
  echo '{'
  echo '  "_comment": "The shipped models (scripts/train-models.sh, scripts/write-model-manifest.sh). trj retarget with no --checkpoint takes the one trained on a built-in motion, else general; trj models lists them. Metrics: held-out test bodies of the general dataset (configs/dataset-general.json), L2-V in cm and the jitter ratio (docs/method.md).",'
  echo '  "format": "trj-models",'
  echo '  "version": 1,'
  echo '  "models": ['
  read -r l2v jit < <(metrics general/metrics.csv "TRJ (general)" "${motions[@]}")
  entry general general/trj.pt trj '[]' \
    "Every built-in motion and pose coverage; BVH and AMASS motions use it. NJF(M_t) with the bone_blend head, 30,000 steps, then the temporal residual, 3,000 steps (models/general/README.md)." \
    '{"config": "configs/experiments/general.json", "data": "configs/dataset-general.json (24 training bodies)", "steps": 33000}' \
    "$l2v" "$jit" "$l2v"
  for m in "${motions[@]}"; do
    [ -f "$m/trj.pt" ] || continue
    read -r l2v jit < <(metrics per-motion/metrics.csv "" "$m")
    read -r gl2v _ < <(metrics per-motion/general.csv "" "$m")
    echo ','
    entry "$m" "$m/trj.pt" trj "[\"$m\"]" \
      "The general TRJ trained 800 steps more on '$m' alone: joint, gradients through 4 windows (configs/models/motion-trj.json)." \
      '{"config": "configs/experiments/models.json", "data": "configs/dataset-general.json, 320-frame sequences, this motion only", "init": "models/general/trj.pt", "steps": 33800}' \
      "$l2v" "$jit" "$gl2v"
  done
  echo
  echo '  ]'
  echo '}'
} > manifest.json.tmp
mv manifest.json.tmp manifest.json
echo "models/manifest.json written"
