#!/usr/bin/env bash
# The residual study's models of the second stage (configs/studies/residual-seeds.json:
# per category, 12 training bodies, seeds 0-2) on the same test bodies and motions with
# the data changed, without training anything:
#   capture-noise  builtin.capture_noise added (1 degree per joint rotation component
#                  and frame, 2 mm on the root: docs/motions.md), as a user's capture
#                  clip would drive them: the jitter claim on noisy input;
#   no-soft-tissue the soft tissue removed from the targets (the part of the motion no
#                  per-frame network can predict): against these, a model that has
#                  learnt the dynamics scores worse than against the real targets.
# Prints, per variant, L2-V and the jitter ratio (prediction's over the ground
# truth's) by row, mean over jump, hop and dance, then mean and sample sd over the
# seeds; writes runs/studies/residual-test-variants/<variant>-<split>.md. Run the second
# stage first.
# Usage: scripts/studies/residual-test-variants.sh [--threads N]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$here"
trj="${TRJ:-${TRJ_BUILD_DIR:-$here/build}/trj}"
threads=2
if [ "${1:-}" = "--threads" ]; then threads="$2"; fi
study=runs/studies/residual-screen
root=runs/studies/residual-test-variants
mkdir -p "$root"
rows=(njf njf-more njf-more-4w trj-frozen trj-bptt4 trj-joint-bptt4)
names=("NJF(M_t) 1000" "NJF(M_t) 1600" "NJF(M_t) 1600, 4 windows a step" "TRJ frozen f_P" "TRJ bptt 4" "TRJ joint bptt 4")
seeds=(0 1 2)
motions=(jump hop dance)
for s in "${seeds[@]}"; do
  for r in "${rows[@]}"; do
    for m in "${motions[@]}"; do
      [ -f "$study/base/seed$s/$r-$m/checkpoints/best.pt" ] || { echo "missing $study/base/seed$s/$r-$m: run the second stage first" >&2; exit 2; }
    done
  done
done
for variant in capture-noise no-soft-tissue; do
  case "$variant" in
    capture-noise) sets=(--set builtin.capture_noise.rotation_deg=1.0 --set builtin.capture_noise.translation_mm=2.0)
                   splits=(test) ;;
    no-soft-tissue) sets=(--set builtin.soft_tissue.enabled=false)
                    splits=(test train) ;;  # does the residual learn the dynamics of the bodies it trains on?
  esac
  out="$root/$variant"
  mkdir -p "$out"
  # The test bodies of every seed's dataset are the same draws (builtin.seed is the
  # dataset's, not the training seed): one dataset per variant serves all seeds. The built-in
  # body draws the training subjects first, so their count stays 12 for the test
  # bodies to be the same; the validation bodies come last and are left out.
  data="$out/data"
  if [ ! -f "$data/manifest.json" ]; then
    "$trj" --threads "$threads" -q make-dataset --config configs/studies/residual/dataset.json --out "$data" \
      --set builtin.val_subjects=0 "${sets[@]}"
  fi
  for split in "${splits[@]}"; do
    for s in "${seeds[@]}"; do
      for m in "${motions[@]}"; do
        res="$out/$split-seed$s-$m"
        [ -f "$res/metrics.csv" ] && continue
        args=()
        for r in "${rows[@]}"; do args+=(--checkpoint "$study/base/seed$s/$r-$m/checkpoints/best.pt"); done
        names_json=$(printf '"%s",' "${names[@]}")
        "$trj" --threads "$threads" -q eval --dataset "$data" "${args[@]}" --out "$res" \
          --set "split=$split" --set "categories=[\"$m\"]" --set "names=[${names_json%,}]" --set preview=false >/dev/null
      done
    done
    # Mean over motions per seed, then mean and sample sd over seeds.
    {
      echo "| row | L2-V $split, $variant | jitter $split, $variant |"
      echo "| --- | --- | --- |"
      for i in "${!rows[@]}"; do
        name="${names[$i]}"
        for s in "${seeds[@]}"; do
          for m in "${motions[@]}"; do
            # The name may hold commas (CSV-quoted); the 11 fields after it are fixed.
            awk -F, -v n="$name" -v s="$s" 'NR > 1 { name = $1; for (i = 2; i <= NF - 11; i++) name = name "," $i;
              gsub(/"/, "", name); if (name == n) print s, $(NF - 7), $(NF - 4) }' "$out/$split-seed$s-$m/metrics.csv"
          done
        done | awk -v n="$name" '{ l[$1] += $2; j[$1] += $3; c[$1]++ }
          END { for (s in l) { ml = l[s] / c[s]; mj = j[s] / c[s]; sl += ml; sj += mj; ql += ml * ml; qj += mj * mj; k++ }
                sdl = k > 1 ? sqrt((ql - sl * sl / k) / (k - 1)) : 0; sdj = k > 1 ? sqrt((qj - sj * sj / k) / (k - 1)) : 0;
                printf "| %s | %.2f ± %.2f | %.2f ± %.2f |\n", n, sl / k, sdl, sj / k, sdj }'
      done
    } | tee "$root/$variant-$split.md"
  done
done
