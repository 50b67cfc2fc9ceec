#!/usr/bin/env bash
# The main job on built-in data, from a fresh machine: installs what is missing,
# builds, then
#   1. evaluates the shipped general model (models/general/, trained by
#      scripts/train-general.sh on every named motion plus pose coverage) on
#      held-out bodies by evaluation set: the rest pose, range sweeps, the CMU clip
#      (when ../shared/data has it) and the named motions   (trj make-dataset, trj eval)
#   2. makes the demo dataset, trains NJF(M_t), TRJ (that NJF trained on jointly with
#      its residual, whole sequences a step), NJF(M_t) with TRJ's extra steps (of one
#      window, and of whole sequences: TRJ's data), VertexODE, and NJF(M_t) started
#      from the general model (its per-category fine-tune), on each motion (jump, hop,
#      dance), two trainings at a time, evaluates them on held-out body shapes and
#      prints the table (trj experiment)
#   3. retargets the built-in dance onto an unseen built-in body and a non-humanoid
#      pawn (and onto ../shared/data's human and cow when they are there), with
#      the dance model and previews                    (trj retarget)
#   4. retargets the CMU clip when ../shared/data has it: trj picks the general
#      model, since the clip is not a built-in category.
# Re-running skips the finished steps. Outputs: runs/demo/ and out/demo/.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$here/scripts/build.sh"
cd "$here"
trj="${TRJ_BUILD_DIR:-$here/build}/trj"
shared="$here/../shared/data"
out=out/demo
start=$(date +%s)

# 1. The general model on what a user cares about.
# (Remade every run, in a few seconds, so that the CMU clip is in it when ../shared is.)
"$trj" make-dataset --config configs/dataset-general.json --out runs/demo/general-data --overwrite
"$trj" eval --config configs/eval-general.json

# 2. Per category, from scratch and from the general model.
"$trj" experiment --config configs/experiments/demo.json

mkdir -p "$out/meshes"
"$trj" -q make-mesh body --seed 4242 --faces 2000 --out "$out/meshes/unseen_body.obj"
"$trj" -q make-mesh pawn --level 4 --out "$out/meshes/pawn.obj"
meshes=(--mesh "$out/meshes/unseen_body.obj" --mesh "$out/meshes/pawn.obj")
for m in human_man spot_low_resolution; do
  if [ -f "$shared/meshes/$m.obj" ]; then meshes+=(--mesh "$shared/meshes/$m.obj"); fi
done
"$trj" retarget --checkpoint runs/demo/demo-dance/checkpoints/best.pt --motion dance --frames 150 "${meshes[@]}" --out "$out/retarget-dance" --preview

if [ -f "$shared/motions/cmu_131_03.bvh" ]; then
  bvh_meshes=()
  for m in human_man spot_low_resolution; do
    if [ -f "$shared/meshes/$m.obj" ]; then bvh_meshes+=(--mesh "$shared/meshes/$m.obj"); fi
  done
  bvh_meshes+=(--mesh "$out/meshes/unseen_body.obj")
  # Given the hop model and the general one, trj uses the general model: the clip
  # is not a built-in category.
  "$trj" retarget --checkpoint runs/demo/demo-hop/checkpoints/best.pt --checkpoint models/general/trj.pt \
    --motion "$shared/motions/cmu_131_03.bvh" "${bvh_meshes[@]}" --out "$out/retarget-cmu" --preview
fi

echo
echo "The general model by evaluation set: runs/demo/results-general/metrics.md"
echo "Per category, on held-out body shapes: runs/demo/results/metrics.md"
echo "Contact sheets: runs/demo/results-general/preview/*/contact_sheet.png, runs/demo/results/*/preview/*/contact_sheet.png,"
echo "  $out/retarget-*/*/preview/contact_sheet.png"
echo "Main job took $(( $(date +%s) - start )) s."
