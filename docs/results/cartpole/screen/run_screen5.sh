#!/usr/bin/env bash
# Fifth screen of time_aligned_reuse with dqn_modelreg on CartPole -> CartPolePixelsV0
# (issue 33), declared on 2026-12-24 before its runs. The fourth screen (run_screen4.sh,
# dropped) carried seed 0's source policy over before any update (jump start 123.5, greedy, on
# BatchNorm's running statistics) but its run started at 31.9: it acts as the authors' code,
# normalising each single frame with its own statistics (act_with_batch_statistics: true).
# One change against the fourth screen: act_with_batch_statistics false (act on the running
# statistics, as the jump start and the exported policy do); distillation weight 1, 1000
# alignment batches, epsilon 0.05 from the start, the same seeds (0, 1) and sources, 200
# episodes, tag distilrun. Kept for the 10-seed runs only if the first 20 episodes' mean return
# is above the third screen's on both seeds (31.5 and 29.4).
#   bash docs/results/cartpole/screen/run_screen5.sh RESULTS_DIR
set -euo pipefail
results=${1:?usage: run_screen5.sh RESULTS_DIR}
.venv/bin/python scripts/reproduce.py cartpole --methods time_aligned_reuse --seeds 0 1 \
    --override exploration_initial_eps=0.05 --override alignment_head_weight=1.0 \
    --override act_with_batch_statistics=false --tag distilrun \
    --results-dir "$results" --curves-dir docs/results/cartpole/runs --resume --workers 1
