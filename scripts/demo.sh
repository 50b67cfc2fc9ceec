#!/usr/bin/env bash
# The main job on built-in data, from a fresh machine: installs what is missing,
# builds, then
#   1. makes the demo dataset, trains NJF(M_t), TRJ (NJF plus its residual),
#      NJF(M_t) with TRJ's extra steps and VertexODE on each of its motions (jump,
#      hop, dance), evaluates them on held-out body shapes and prints the table
#                                                      (trj experiment)
#   2. retargets the built-in dance onto an unseen built-in body and a non-humanoid
#      pawn (and onto ../shared/data's human and cow when they are there), with
#      the dance model and previews                    (trj retarget)
#   3. retargets the CMU hop clip with the hop model when ../shared/data has it.
# Re-running skips the finished steps. Outputs: runs/demo/ and out/demo/.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$here/scripts/build.sh"
cd "$here"
trj="${TRJ_BUILD_DIR:-$here/build}/trj"
shared="$here/../shared/data"
out=out/demo
start=$(date +%s)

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
  "$trj" retarget --checkpoint runs/demo/demo-hop/checkpoints/best.pt --motion "$shared/motions/cmu_131_03.bvh" "${bvh_meshes[@]}" \
    --out "$out/retarget-cmu" --preview
fi

echo
echo "Evaluation on held-out body shapes: runs/demo/results/metrics.md"
echo "Contact sheets: runs/demo/results/*/preview/*/contact_sheet.png, $out/retarget-*/*/preview/contact_sheet.png"
echo "Main job took $(( $(date +%s) - start )) s."
