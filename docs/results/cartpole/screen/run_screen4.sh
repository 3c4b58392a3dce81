#!/usr/bin/env bash
# Fourth screen of time_aligned_reuse with dqn_modelreg on CartPole -> CartPolePixelsV0
# (issue 33), declared on 2026-12-24 before its runs. The third screen (run_screen3.sh, kept)
# measured that its aligned encoder gives the source's Q head no working policy: greedy actions
# agree with the source's at chance (aligned_action_agreement.py) although the pairs fit 94-96%
# of the latents' variance on seed 1. One change against the third screen: policy distillation
# in the alignment fit, `alignment_head_weight: 1` at the default `alignment_head_temperature`
# 0.01 (Rusu et al. 2016's), so that the fit goes after what the frozen Q head does with the
# latent; 1000 alignment batches, epsilon 0.05 from the start, the same seeds (0, 1) and
# sources, 200 episodes, tag distil. Kept for the 10-seed runs only if the first 20 episodes'
# mean return is above the third screen's on both seeds (31.5 and 29.4); the jump start before
# any update (`inspect --jump-start`) is measured beside it.
#   bash docs/results/cartpole/screen/run_screen4.sh RESULTS_DIR
set -euo pipefail
results=${1:?usage: run_screen4.sh RESULTS_DIR}
.venv/bin/python scripts/reproduce.py cartpole --methods time_aligned_reuse --seeds 0 1 \
    --override exploration_initial_eps=0.05 --override alignment_head_weight=1.0 --tag distil \
    --results-dir "$results" --curves-dir docs/results/cartpole/runs --resume --workers 1
