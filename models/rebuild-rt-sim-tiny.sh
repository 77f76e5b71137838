#!/usr/bin/env bash
# Rebuilds models/rt-sim-tiny (and its no-reasoning-a twin) from nothing, on a CPU: the data the
# simulated workcell renders, the Reasoning Tuning dataset, a tiny LLaVA built in code, training
# through `train`, and the export. Every step is seeded; run from the repository root.
#   bash models/rebuild-rt-sim-tiny.sh [WORK_DIR]        (default WORK_DIR: ./work-rt-sim)
# On the 2-core development machine it took about an hour per model (see BENCHMARKS.md).
set -euo pipefail
export MUJOCO_GL="${MUJOCO_GL:-egl}"
W="${1:-work-rt-sim}"
R=".venv/bin/rtgrasp-robot"
SEED="${SEED:-0}"
STEPS="${STEPS:-3000}"

# 1. 25 categories x 28 objects x 4 placements, none of them shaped like a household.yaml object.
$R dataset sim --out "$W/sim-cornell" --objects-per-category 28 --images-per-object 4 --seed 0 --workers 2
# 2. 4 samples per image; a fixed camera's images, so little rotation and zoom.
$R dataset build "$W/sim-cornell" --out "$W/data" --objects "$W/sim-cornell/objects.csv" --samples-per-image 4 \
  --variants rt,no-reasoning-a --max-rotation-deg 15 --zoom 0.95,1.05 --max-shift-px 40 --seed 0 --workers 2
# 3. The tiny LLaVA: 100 px input in 10 px patches, CLIP 64x2, Llama 128x4, 1,000-token BPE.
$R model tiny --out "$W/base" --image-size 100 --patch-size 10 --vision-hidden 64 --vision-layers 2 \
  --text-hidden 128 --text-layers 4 --vocab-size 1000 --fan-in-init --sincos-positions --templates-corpus --seed 0
# 4. Every weight trains; object-wise fold 0 is held out (its objects are never trained on).
for VARIANT in rt no-reasoning-a; do
  OMP_NUM_THREADS=1 $R train --data "$W/data" --variant "$VARIANT" --split object-wise --fold 0 --base "$W/base" \
    --strategy full --lr 1e-3 --batch-size 16 --per-device-batch 16 --max-steps "$STEPS" --save-steps 500 \
    --validate-every 500 --validation-samples 64 --seed "$SEED" --out "$W/run-$VARIANT-s$SEED" &
done
wait
# 5. The shipped folder: the whole model, its run card and checksums.
$R model export "$W/run-rt-s$SEED" --out models/rt-sim-tiny --force
$R model export "$W/run-no-reasoning-a-s$SEED" --out "$W/no-reasoning-a-sim-tiny" --force
