#!/usr/bin/env bash
# Third screen of time_aligned_reuse with dqn_modelreg on CartPole -> CartPolePixelsV0
# (issue 33), declared on 2026-12-24 before its runs. The second screen (run_screen2.sh)
# left epsilon-greedy exploration as the suspect: the shipped schedule starts at 0.9, so the
# loaded Q head hardly acts in the first 20 episodes. One change against the first screen:
# exploration_initial_eps 0.05 (the final epsilon: the loaded Q head acts from the first
# step); 1000 alignment batches as shipped, the same seeds (0, 1) and sources, 200 episodes,
# tag eps005. Kept for the 10-seed runs only if the first 20 episodes' mean return is
# clearly above single's (20.3) on both seeds.
#   bash docs/results/cartpole/screen/run_screen3.sh RESULTS_DIR
set -euo pipefail
results=${1:?usage: run_screen3.sh RESULTS_DIR}
.venv/bin/python scripts/reproduce.py cartpole --methods time_aligned_reuse --seeds 0 1 \
    --override exploration_initial_eps=0.05 --tag eps005 \
    --results-dir "$results" --curves-dir docs/results/cartpole/runs --resume --workers 2
