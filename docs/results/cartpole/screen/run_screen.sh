#!/usr/bin/env bash
# A first screen of time_aligned_reuse with dqn_modelreg on CartPole -> CartPolePixelsV0
# (issue 33), declared on 2026-12-24 before its runs: seeds 0 and 1, 200 episodes, the shipped
# CartPole source (200 episodes) and trainer_configs/CartPolePixels_time_aligned_reuse.yaml as
# shipped (1000 alignment batches, lambda 0, the source's Q head loaded into the Q-network and
# its target). The baseline is the committed single at the same code
# (docs/results/cartpole/runs/CartPolePixelsV0-singlererun-s*.csv).
#   bash docs/results/cartpole/screen/run_screen.sh RESULTS_DIR
set -euo pipefail
results=${1:?usage: run_screen.sh RESULTS_DIR}
.venv/bin/python scripts/reproduce.py cartpole --methods time_aligned_reuse --seeds 0 1 \
    --results-dir "$results" --curves-dir docs/results/cartpole/runs --resume --workers 1
