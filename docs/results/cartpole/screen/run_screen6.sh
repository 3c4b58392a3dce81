#!/usr/bin/env bash
# Sixth screen of time_aligned_reuse with dqn_modelreg on CartPole -> CartPolePixelsV0
# (issue 33), declared on 2026-12-24 before its runs. The fifth screen (run_screen5.sh,
# dropped) showed that the jump start of the source's Q head on the aligned encoder rests on
# BatchNorm's running statistics (28.9 / 19.2 / 27.9 / 123.5 for the same weights): the
# authors' pixel encoder has BatchNorm after each convolution. One change against the fourth
# screen (run_screen4.sh): the target's encoder without BatchNorm, `pixel_encoder: mlagents`
# (ML-Agents' simple visual encoder, network_settings as shipped: 32 hidden units, 1 layer),
# so act_with_batch_statistics has nothing to act on and is set false; distillation weight 1
# (temperature 0.01), 1000 alignment batches, epsilon 0.05 from the start, the same seeds
# (0, 1) and sources, 200 episodes, tag nobn. Kept for the 10-seed runs only if the first 20
# episodes' mean return is above the third screen's on both seeds (31.5 and 29.4).
#   bash docs/results/cartpole/screen/run_screen6.sh RESULTS_DIR
set -euo pipefail
results=${1:?usage: run_screen6.sh RESULTS_DIR}
.venv/bin/python scripts/reproduce.py cartpole --methods time_aligned_reuse --seeds 0 1 \
    --override exploration_initial_eps=0.05 --override alignment_head_weight=1.0 \
    --override pixel_encoder=mlagents --override act_with_batch_statistics=false --tag nobn \
    --results-dir "$results" --curves-dir docs/results/cartpole/screen/runs --resume --workers 1
