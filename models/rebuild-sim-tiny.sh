#!/usr/bin/env bash
# Rebuilds the two shipped models, models/no-reasoning-a-sim-tiny and models/rt-sim-tiny, from
# nothing, on a CPU: the data the simulated workcell renders, the Reasoning Tuning dataset, a tiny
# LLaVA built in code, training through `train` (two stages), and the export with checksums.
# Every step is seeded. Run from the repository root:
#   bash models/rebuild-sim-tiny.sh [WORK_DIR]        (default WORK_DIR: ./work-sim-tiny)
#   bash models/rebuild-sim-tiny.sh WORK_DIR --next-recipe   (a draft of issue 26's recipe: see below)
# On the 2-core development machine, shared with other jobs, it took about 2 hours (BENCHMARKS.md).
set -euo pipefail
export MUJOCO_GL="${MUJOCO_GL:-egl}" OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}"
W="${1:-work-sim-tiny}"
R=".venv/bin/rtgrasp-robot"
COMMON=(--data "$W/data" --split object-wise --fold 0 --strategy full --batch-size 16 --per-device-batch 16
        --save-steps 500 --validate-every 500 --validation-samples 64)

# 1. 25 categories x 28 objects x 4 placements, none of them shaped like a household.yaml object.
$R dataset sim --out "$W/sim-cornell" --objects-per-category 28 --images-per-object 4 --seed 0 --workers 2
# 2. 4 samples per image; a fixed camera's images, so little rotation and zoom (11,200 samples).
$R dataset build "$W/sim-cornell" --out "$W/data" --objects "$W/sim-cornell/objects.csv" --samples-per-image 4 \
  --variants rt,no-reasoning-a --max-rotation-deg 15 --zoom 0.95,1.05 --max-shift-px 40 --seed 0 --workers 2
# ---------------------------------------------------------------------------------------------
# DRAFT, issue 26: the next recipe, behind a flag; not the shipped models, which the other steps
# reproduce. `bash models/rebuild-sim-tiny.sh WORK_DIR --next-recipe` runs steps 1-2 (the data),
# then these two, and stops. The model stays in WORK_DIR: export it with `model export` only once
# it has been measured in the closed loop against `geometric`. A 400-step comparison of the two
# recipes on a small dataset is in BENCHMARKS.md ("A model that can see a handle").
# NEXT-RECIPE 1. The base: a convolutional stem (BiT, one token per 16 px) feeding the ViT, at a
#    160 px input: still 10x10 image tokens, but convolutions see every pixel of each 40 px of the crop.
# NEXT-RECIPE 2. rt from that base, each pose token weighing 4 reasoning tokens in the loss.
if [ "${2:-}" = "--next-recipe" ]; then
  $R model tiny --out "$W/base-conv" --vision-tower conv-stem --image-size 160 --patch-size 16 --vision-hidden 64 \
    --vision-layers 2 --text-hidden 128 --text-layers 4 --vocab-size 1000 --fan-in-init --sincos-positions --templates-corpus --seed 0
  $R train "${COMMON[@]}" --variant rt --base "$W/base-conv" --lr 1e-3 --max-steps 5000 --pose-weight 4 --seed 0 \
    --out "$W/run-rt-conv-pw4-s0"
  exit 0
fi
# 3. The tiny LLaVA: 100 px input in 10 px patches, CLIP 64x2, Llama 128x4, a 1,000-token BPE.
$R model tiny --out "$W/base" --image-size 100 --patch-size 10 --vision-hidden 64 --vision-layers 2 \
  --text-hidden 128 --text-layers 4 --vocab-size 1000 --fan-in-init --sincos-positions --templates-corpus --seed 0
# 4. Stage 1, from the random model, both variants side by side: 3,000 steps of 16, lr 1e-3.
#    Object-wise fold 0 is held out: the validation curve is on objects never trained on.
for V in rt no-reasoning-a; do
  $R train "${COMMON[@]}" --variant "$V" --base "$W/base" --lr 1e-3 --max-steps 3000 --seed 0 --out "$W/run-$V-s0" &
done
wait
# 5. Stage 2, 2,000 more steps at lr 5e-4, both from stage 1's no-reasoning-a model (which has
#    learnt where objects are): no-reasoning-a goes on; rt learns to reason first (a curriculum).
$R train "${COMMON[@]}" --variant no-reasoning-a --base "$W/run-no-reasoning-a-s0/model" --lr 5e-4 --max-steps 2000 \
  --seed 1 --out "$W/run-no-reasoning-a-s0-stage2" &
$R train "${COMMON[@]}" --variant rt --base "$W/run-no-reasoning-a-s0/model" --lr 5e-4 --max-steps 2000 \
  --seed 1 --out "$W/run-rt-from-nra-stage2" &
wait
# 6. The shipped no-reasoning-a folder: the whole model, its run card and checksums.
$R model export "$W/run-no-reasoning-a-s0-stage2" --out models/no-reasoning-a-sim-tiny --force
# 7. rt only: the same build with 30% of the eligible samples turned into refinement dialogues (a
#    negative grasp, "grasp the handle instead", a positive), and 400 more steps on it.
$R dataset build "$W/sim-cornell" --out "$W/data-refine" --objects "$W/sim-cornell/objects.csv" --samples-per-image 4 \
  --variants rt,no-reasoning-a --max-rotation-deg 15 --zoom 0.95,1.05 --max-shift-px 40 --seed 0 --workers 2 --refinement-fraction 0.3
$R train --data "$W/data-refine" --split object-wise --fold 0 --strategy full --batch-size 16 --per-device-batch 16 \
  --save-steps 400 --validate-every 400 --validation-samples 16 --variant rt --base "$W/run-rt-from-nra-stage2/model" \
  --lr 5e-4 --max-steps 400 --seed 2 --out "$W/run-rt-refine"
$R model export "$W/run-rt-refine" --out models/rt-sim-tiny --force

