#!/usr/bin/env bash
# Round 2 of the "Transfer that pays" screen (issue 33), declared after round 1
# (run_screen.sh) and before its own runs (2026-12-24). Same seeds (0, 1), budget (100k),
# sources and results folder as round 1. What round 1 showed that these test:
# - the reuse runs without pairs (C, D) never left the random policy's return: the loaded
#   entropy coefficient (0.018, the converged source's) leaves an unbound encoder with no
#   exploration -> J starts from init_entcoef;
# - time_aligned_reuse (F) started at 3.9 and fell to 0.3 within 8k steps, while its policy head
#   was held: the regulariser (lambda 10, gradient also through phi(o')) pulled the aligned
#   encoder away from the source's latents; the alignment's loss was still falling at 1000
#   batches (0.0062; the mean latent gives 0.0295) -> H and I with lambda 0 and 10000 batches,
#   I without the critic warm-up, and K the paper's time_aligned with the same 10000 batches
#   and no heads (what the heads add).
#   bash docs/results/3dball/screen/run_screen2.sh RESULTS_DIR
set -euo pipefail
results=${1:?usage: run_screen2.sh RESULTS_DIR}
common=(--seeds 0 1 --target-steps 100000 --summary-freq 4000 --results-dir "$results"
        --curves-dir docs/results/3dball/screen/runs --resume --workers 2)
py=.venv/bin/python
# H: pairs fit the actor's encoder for 10000 batches, heads loaded, no regulariser, 10k critic warm-up.
$py scripts/reproduce.py 3dball --methods time_aligned_reuse --tag pairsfree "${common[@]}" \
    --override regularizer_weight=0.0 --override alignment_epochs=10000 \
    --override critic_warmup_steps=10000
# I: H without the critic warm-up.
$py scripts/reproduce.py 3dball --methods time_aligned_reuse --tag pairsnow "${common[@]}" \
    --override regularizer_weight=0.0 --override alignment_epochs=10000 \
    --override critic_warmup_steps=0
# K: the paper's time_aligned with the same 10000 batches, heads not loaded.
$py scripts/reproduce.py 3dball --methods time_aligned --tag long "${common[@]}" \
    --override alignment_epochs=10000
# J: E (binding warm-up, critic warm-up, no-change L_P, moments) starting from init_entcoef.
$py scripts/reproduce.py 3dball --methods transfer_reuse --tag boundalpha "${common[@]}" \
    --override binding_warmup_steps=10000 --override critic_warmup_steps=10000 \
    --override transition_loss_normalization=no_change --override latent_moment_weight=1.0 \
    --override reuse_entropy_coefficient=false
