#!/usr/bin/env bash
# Rebuilds the two shipped models, models/no-reasoning-a-sim-tiny and models/rt-sim-tiny, from
# nothing, on a CPU: the data the simulated workcell renders, the Reasoning Tuning dataset, a tiny
# LLaVA built in code, training through `train`, and the export with checksums.
# Every step is seeded. Run from the repository root:
#   bash models/rebuild-sim-tiny.sh [WORK_DIR]        (default WORK_DIR: ./work-sim-tiny)
# On the 2-core development machine, shared with other jobs, the no-reasoning-a steps took about 2 hours and
# the rt steps (7-10) about 2.5 hours (BENCHMARKS.md). Each `dataset build` prints the dataset's hash; the
# run cards hold the hashes the shipped models were trained on. no-reasoning-a was retrained by this script
# on 2026-12-25 (its card holds step 2's hash, f5014544c5f3). The shipped rt model was trained before the
# labeller read a grasp's height from the highest surface between the open pads (as `run` does,
# 2026-12-24), so step 1 labels one of its 700 objects differently (toy_010: one grasp's rectangle is 75 mm
# wide, not 74, in its 4 images), and steps 2, 9 and 11 print hashes that differ from its card's. The rt
# model this script trained on 2026-12-25 lifted fewer household trials (124/135 against 127/135; models/README.md).
# The script can be stopped (Ctrl-C) and run again with the same WORK_DIR, in another sitting: a
# step whose output is complete is skipped, a training step with checkpoints continues from the
# last one (`train --resume`, the same data order), and an output left half-written is replaced.
set -euo pipefail
export MUJOCO_GL="${MUJOCO_GL:-egl}" OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}"
W="${1:-work-sim-tiny}"
R="${RTGRASP_ROBOT:-.venv/bin/rtgrasp-robot}"  # the command the steps call (tests/test_rebuild_script.py records it instead)

# unless_done MARKER OUT COMMAND...: run COMMAND unless OUT/MARKER, the file it writes last, exists
# (`dataset build` and `model tiny` write their folder whole or not at all).
unless_done() {
  local marker=$1 out=$2; shift 2
  if [ ! -e "$out/$marker" ]; then "$@"; return; fi
  echo "rebuild: $out is complete; skipped$(grep -o '"sha256": "[0-9a-f]*"' "$out/$marker" 2> /dev/null | sed 's/"sha256": /; its sha256 /')"
}
# `dataset sim` writes as it goes: a half-written folder is written over (--force).
sim_once() {
  local out=$1; shift
  if [ -d "$out" ] && [ ! -e "$out/manifest.json" ] && [ -n "$(ls -A "$out")" ]; then set -- "$@" --force; fi
  unless_done manifest.json "$out" $R dataset sim --out "$out" "$@"
}
# train_step OUT ARGS...: `train ARGS... --out OUT`, skipped once OUT has its run card, resumed from
# OUT's last checkpoint where it has one.
train_step() {
  local out=$1; shift
  if [ -e "$out/run_card.json" ]; then echo "rebuild: $out is trained; skipped"; return; fi
  if compgen -G "$out/checkpoint-*" > /dev/null; then $R train "$@" --out "$out" --resume; else $R train "$@" --out "$out"; fi
}
COMMON=(--data "$W/data" --split object-wise --fold 0 --strategy full --batch-size 16 --per-device-batch 16
        --save-steps 500 --validate-every 500 --validation-samples 64)

# 1. 25 categories x 28 objects x 4 placements, none of them shaped like a household.yaml object.
sim_once "$W/sim-cornell" --objects-per-category 28 --images-per-object 4 --seed 0 --workers 2
# 2. 4 samples per image; a fixed camera's images, so little rotation and zoom (11,200 samples).
unless_done build.json "$W/data" $R dataset build "$W/sim-cornell" --out "$W/data" --object-map "$W/sim-cornell/objects.csv" --samples-per-image 4 \
  --variants rt,no-reasoning-a --max-rotation-deg 15 --zoom 0.95,1.05 --max-shift-px 40 --seed 0 --workers 2
# 3. The tiny LLaVA: 100 px input in 10 px patches, CLIP 64x2, Llama 128x4, a 1,000-token BPE.
unless_done model.safetensors "$W/base" $R model tiny --out "$W/base" --image-size 100 --patch-size 10 --vision-hidden 64 --vision-layers 2 \
  --text-hidden 128 --text-layers 4 --vocab-size 1000 --fan-in-init --sincos-positions --templates-corpus --seed 0
# 4. no-reasoning-a, stage 1, from the random model: 3,000 steps of 16, lr 1e-3.
#    Object-wise fold 0 is held out: the validation curve is on objects never trained on.
train_step "$W/run-no-reasoning-a-s0" "${COMMON[@]}" --variant no-reasoning-a --base "$W/base" --lr 1e-3 --max-steps 3000 --seed 0
# 5. Stage 2, 2,000 more steps at lr 5e-4.
train_step "$W/run-no-reasoning-a-s0-stage2" "${COMMON[@]}" --variant no-reasoning-a --base "$W/run-no-reasoning-a-s0/model" --lr 5e-4 --max-steps 2000 \
  --seed 1
# 6. The shipped no-reasoning-a folder: the whole model, its run card and checksums.
$R model export "$W/run-no-reasoning-a-s0-stage2" --out models/no-reasoning-a-sim-tiny --force
# 7. rt, issue 26's recipe: a convolutional stem (BiT, one token per 16 px, built by transformers
#    as DPT's hybrid encoder) feeding the ViT at a 160 px input, still 10x10 image tokens; the
#    same language model and tokenizer sizes as step 3.
unless_done model.safetensors "$W/base-conv" $R model tiny --out "$W/base-conv" --vision-tower conv-stem --image-size 160 --patch-size 16 --vision-hidden 64 \
  --vision-layers 2 --text-hidden 128 --text-layers 4 --vocab-size 1000 --fan-in-init --sincos-positions --templates-corpus --seed 0
# 8. rt from that random model: 4,500 steps of 16 at lr 1e-3 (cosine), each pose token weighing 4
#    reasoning tokens in the loss (`--pose-weight 4`), on the data of step 2.
train_step "$W/run-rt-conv" --data "$W/data" --split object-wise --fold 0 --strategy full --batch-size 16 --per-device-batch 16 --save-steps 500 \
  --validate-every 1500 --validation-samples 16 --variant rt --base "$W/base-conv" --lr 1e-3 --max-steps 4500 --pose-weight 4 \
  --seed 0
# 9. rt, stage 2: the same build with 30% of the eligible samples turned into refinement dialogues
#    ("grasp the handle instead") and 30% into correction dialogues (a failing grasp, the words
#    `run --attempts` says about it, a right one), 600 more steps at lr 5e-4; then the export.
unless_done build.json "$W/data-dialogues" $R dataset build "$W/sim-cornell" --out "$W/data-dialogues" --object-map "$W/sim-cornell/objects.csv" --samples-per-image 4 \
  --variants rt,no-reasoning-a --max-rotation-deg 15 --zoom 0.95,1.05 --max-shift-px 40 --seed 0 --workers 2 \
  --refinement-fraction 0.3 --correction-fraction 0.3
train_step "$W/run-rt-conv-dialogues" --data "$W/data-dialogues" --split object-wise --fold 0 --strategy full --batch-size 16 --per-device-batch 16 \
  --save-steps 600 --validate-every 600 --validation-samples 16 --variant rt --base "$W/run-rt-conv/model" --lr 5e-4 \
  --max-steps 600 --pose-weight 4 --seed 1
# 10. rt, stage 3: 2,400 steps at lr 5e-4 on the same build, each token that names the object's
#     category (where its template parts from other categories') weighing 16 reasoning tokens;
#     then the export (`train` writes the templates file beside the model).
train_step "$W/run-rt-conv-named" --data "$W/data-dialogues" --split object-wise --fold 0 --strategy full --batch-size 16 --per-device-batch 16 \
  --save-steps 400 --validate-every 800 --validation-samples 16 --variant rt --base "$W/run-rt-conv-dialogues/model" \
  --lr 5e-4 --max-steps 2400 --pose-weight 4 --category-weight 16 --seed 2
# 11. rt, stage 4: the object's window. The same images, each crop cut to a square of at least
#     200 crop px around the object (its box from step 1's depth), enlarged to 400 px, so the model
#     sees the object at twice the scale (`--object-window 200`); 3,000 steps at lr 5e-4 from stage
#     3, then the export (`train` writes object_window.json beside the model, and the predictor cuts
#     the same window around the object it segments in depth).
unless_done build.json "$W/data-window" $R dataset build "$W/sim-cornell" --out "$W/data-window" --object-map "$W/sim-cornell/objects.csv" --samples-per-image 4 \
  --variants rt,no-reasoning-a --max-rotation-deg 15 --zoom 0.95,1.05 --max-shift-px 40 --seed 0 --workers 2 \
  --refinement-fraction 0.3 --correction-fraction 0.3 --object-window 200
train_step "$W/run-rt-window" --data "$W/data-window" --split object-wise --fold 0 --strategy full --batch-size 16 --per-device-batch 16 \
  --save-steps 500 --validate-every 1000 --validation-samples 16 --variant rt --base "$W/run-rt-conv-named/model" \
  --lr 5e-4 --max-steps 3000 --pose-weight 4 --category-weight 16 --seed 3
$R model export "$W/run-rt-window" --out models/rt-sim-tiny --force
