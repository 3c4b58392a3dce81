#!/usr/bin/env bash
# Second screen of time_aligned_reuse with dqn_modelreg on CartPole -> CartPolePixelsV0
# (issue 33), declared on 2026-12-24 before its runs. The first screen (run_screen.sh) gave
# no jump start, and the pairs fit poorly: 1000 alignment batches explained 15% of the source
# latents' variance (3DBallHard: ~90% with 10000). One change: 4000 alignment batches
# (alignment_epochs; ~8 min of pre-training at 0.1-0.14 s a batch), everything else as
# shipped, the same seeds (0, 1) and sources (the first screen's, reused from RESULTS_DIR),
# 200 episodes, tag a4000. Kept for the 10-seed runs only if the first 20 episodes' mean
# return is clearly above single's (20.3) on both seeds.
#   bash docs/results/cartpole/screen/run_screen2.sh RESULTS_DIR
set -euo pipefail
results=${1:?usage: run_screen2.sh RESULTS_DIR}
.venv/bin/python scripts/reproduce.py cartpole --methods time_aligned_reuse --seeds 0 1 \
    --override alignment_epochs=4000 --tag a4000 \
    --results-dir "$results" --curves-dir docs/results/cartpole/runs --resume --workers 2
