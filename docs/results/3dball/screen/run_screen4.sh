#!/usr/bin/env bash
# Round 4 of the "Transfer that pays" screen (issue 33), declared after round 3 and before its
# own runs (2026-12-24). Same seeds (0, 1), budget (100k), sources and results folder.
# What round 3 showed: with the critic warm-up made (M) the loaded policy still falls within
# 4-8k steps of full SAC; kickstarting (N, P) holds it at 57-100 while its weight lasts and it
# falls within 4k steps of the weight reaching 0 (60k). Suspect: in these lambda-0 runs V's
# encoder is never bound (only the actor's is fitted to the pairs), yet V's loaded head reads
# it, so SAC's Q targets r + gamma V(o') are the source's head on a random latent. These test
# V learned anew (reuse_value_head: false):
# - Q: M with reuse_value_head false (the critic warm-up trains V from scratch too);
# - R: Q with N's kickstarting (weight 1 falling to 0 over 50k).
#   bash docs/results/3dball/screen/run_screen4.sh RESULTS_DIR
set -euo pipefail
results=${1:?usage: run_screen4.sh RESULTS_DIR}
common=(--seeds 0 1 --target-steps 100000 --summary-freq 4000 --results-dir "$results"
        --curves-dir docs/results/3dball/screen/runs --resume --workers 2)
pairs=(--override regularizer_weight=0.0 --override alignment_epochs=10000
       --override critic_warmup_steps=10000 --override reuse_value_head=false)
py=.venv/bin/python
# Q
$py scripts/reproduce.py 3dball --methods time_aligned_reuse --tag pairsnewv "${common[@]}" \
    "${pairs[@]}"
# R
$py scripts/reproduce.py 3dball --methods time_aligned_reuse --tag pairsnewvkick "${common[@]}" \
    "${pairs[@]}" --override kickstart_weight=1.0 --override kickstart_steps=50000
