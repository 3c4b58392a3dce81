#!/usr/bin/env bash
# The "Transfer that pays" screen on 3DBall -> 3DBallHard (issue 33), declared before its runs
# (2026-12-24): every variant with its settings, seeds 0 and 1, 100k target steps, the shipped
# 3DBall source (120k steps, one per seed, shared by every variant). Usage, from the
# repository root:
#   bash docs/results/3dball/screen/run_screen.sh RESULTS_DIR
# Rerun the same command to go on after a stop (finished runs are skipped). The curves land in
# docs/results/3dball/screen/runs/. 100k target steps instead of 300k: the regulariser's
# linear schedule (lambda 10 -> 0 at max_steps) falls three times as fast as in the 300k runs.
set -euo pipefail
results=${1:?usage: run_screen.sh RESULTS_DIR}
common=(--seeds 0 1 --target-steps 100000 --summary-freq 4000 --results-dir "$results"
        --curves-dir docs/results/3dball/screen/runs --resume --workers 2)
py=.venv/bin/python
# C: the source's heads (policy, V, entropy coefficient) loaded and trained on, no warm-up.
$py scripts/reproduce.py 3dball --methods transfer_reuse --tag heads "${common[@]}" \
    --override binding_warmup_steps=0 --override critic_warmup_steps=0
# A: single, the baseline at the same code and budget.
$py scripts/reproduce.py 3dball --methods single "${common[@]}"
# D: C with 10k steps of binding (the regulariser alone trains the encoders), then 10k of
# critic warm-up (the critics alone learn while the loaded policy acts).
$py scripts/reproduce.py 3dball --methods transfer_reuse --tag warm "${common[@]}" \
    --override binding_warmup_steps=10000 --override critic_warmup_steps=10000
# F: time-aligned pairs fit the actor's encoder, then heads loaded, 10k of critic warm-up.
$py scripts/reproduce.py 3dball --methods time_aligned_reuse --tag pairs "${common[@]}" \
    --override critic_warmup_steps=10000
# E: D with L_P normalised by the no-change error and the latents' moments matched (kappa 1).
$py scripts/reproduce.py 3dball --methods transfer_reuse --tag bound "${common[@]}" \
    --override binding_warmup_steps=10000 --override critic_warmup_steps=10000 \
    --override transition_loss_normalization=no_change --override latent_moment_weight=1.0
# G: the paper's transfer with E's binding losses, no heads (does the binding itself improve?).
$py scripts/reproduce.py 3dball --methods transfer --tag bound "${common[@]}" \
    --override transition_loss_normalization=no_change --override latent_moment_weight=1.0
# B: the paper's transfer as shipped.
$py scripts/reproduce.py 3dball --methods transfer "${common[@]}"
