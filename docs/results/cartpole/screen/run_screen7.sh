#!/usr/bin/env bash
# Seventh screen of time_aligned_reuse with dqn_modelreg on CartPole -> CartPolePixelsV0
# (issue 33), declared on 2026-12-24 (session 26) before its runs. Every earlier screen fitted
# the pixel encoder to the default number of pairs, 10% of the source's training steps (the
# paper's N): 2742 and 2035 pairs on seeds 0 and 1, about 20 episodes of the source, for a
# convolutional encoder; the sixth screen's fit matched the source head's actions on those
# pairs (divergence 0.09) and did not carry to the states the new policy visits. One change:
# `alignment_pairs: 20000` (about 7-10x; recorded in their own file beside the default one),
# on two variants, the same seeds (0, 1) and sources, 200 episodes:
#   p20k      the third screen's eps005 (time_aligned_reuse as in cartpole_reuse.yaml)
#   p20knobn  the sixth screen's nobn (distillation weight 1, temperature 0.01, the encoder
#             without BatchNorm, epsilon 0.05 from the start)
# 1000 alignment batches of 256 as before (about 13 passes over 20000 pairs instead of 90-130
# over 2000-2700). Each variant is kept for 10-seed runs only if its first 20 episodes' mean
# return is above the third screen's on both seeds (31.5 and 29.4), the rule of screens 4-6.
# The pairs cost source and target environment steps (20000 each), not training steps; said
# beside the result.
#   bash docs/results/cartpole/screen/run_screen7.sh RESULTS_DIR
set -euo pipefail
results=${1:?usage: run_screen7.sh RESULTS_DIR}
python=${PYTHON:-.venv/bin/python}
"$python" scripts/reproduce.py cartpole --methods time_aligned_reuse --seeds 0 1 \
    --override exploration_initial_eps=0.05 --alignment-pairs 20000 --tag p20k \
    --results-dir "$results" --curves-dir docs/results/cartpole/screen/runs --resume --workers 1
"$python" scripts/reproduce.py cartpole --methods time_aligned_reuse --seeds 0 1 \
    --override exploration_initial_eps=0.05 --override alignment_head_weight=1.0 \
    --override pixel_encoder=mlagents --override act_with_batch_statistics=false \
    --alignment-pairs 20000 --tag p20knobn \
    --results-dir "$results" --curves-dir docs/results/cartpole/screen/runs --resume --workers 1
