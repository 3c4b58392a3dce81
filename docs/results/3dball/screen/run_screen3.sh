#!/usr/bin/env bash
# Round 3 of the "Transfer that pays" screen (issue 33), declared after round 2's first runs
# and before its own (2026-12-24). Same seeds (0, 1), budget (100k), sources and results folder.
# What round 2 showed that these test:
# - with 10000 alignment batches and lambda 0 (H, I) the loaded policy plays 100 from the first
#   summaries, and falls to ~0.2 within 4-8k steps of full SAC, relearning only after ~90k;
# - H's critic warm-up did not happen: the warm-ups counted the trainer's step, which a good
#   policy's 12 x 1000-step trajectories move past 10k before their updates are made (H and I
#   are the same run; fixed since: the warm-ups count updates) -> M repeats H;
# - kickstarting (KL from the policy full training began with, falling to 0 over 50k steps)
#   at two weights -> N (1), P (10), both with M's critic warm-up.
#   bash docs/results/3dball/screen/run_screen3.sh RESULTS_DIR
set -euo pipefail
results=${1:?usage: run_screen3.sh RESULTS_DIR}
common=(--seeds 0 1 --target-steps 100000 --summary-freq 4000 --results-dir "$results"
        --curves-dir docs/results/3dball/screen/runs --resume --workers 2)
pairs=(--override regularizer_weight=0.0 --override alignment_epochs=10000
       --override critic_warmup_steps=10000)
py=.venv/bin/python
# M: H again, its critic warm-up now made.
$py scripts/reproduce.py 3dball --methods time_aligned_reuse --tag pairswarm "${common[@]}" \
    "${pairs[@]}"
# N: M with kickstarting, weight 1 falling to 0 over 50k steps.
$py scripts/reproduce.py 3dball --methods time_aligned_reuse --tag pairskick "${common[@]}" \
    "${pairs[@]}" --override kickstart_weight=1.0 --override kickstart_steps=50000
# P: M with kickstarting, weight 10 falling to 0 over 50k steps.
$py scripts/reproduce.py 3dball --methods time_aligned_reuse --tag pairskickten "${common[@]}" \
    "${pairs[@]}" --override kickstart_weight=10.0 --override kickstart_steps=50000
