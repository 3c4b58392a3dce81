# Round 7 of the "Transfer that pays" screen (issue 33; docs/results/3dball/README.md), declared
# on 2026-12-24 (session 28) before its runs. Same seeds (0, 1), sources (the shipped 3DBall
# source, 120k), budget (100k, summaries every 4k) and update path (mlagents) as rounds 1-6.
# New: mode inherit as round 6 kept it (trainer_configs/3DBallHard_inherit.yaml) with
# `new_input_statistics_steps: 4000`: the new inputs (the 8 older frames of position delta and
# rotation) are normalised with the mean and variance of this run's first 4000 steps instead of
# ML-Agents' prior (mean 0, variance 1) counted as the source's 120k steps, which shrinks inputs
# of spread 0.01-0.1 by 10-100x for the whole run (trainers/new_input_statistics.py; measured
# on the Hopper inherit run at 80k: the new columns' normalisers' spread 308x their data's,
# median over the 80 columns). Why 4000: one summary period, this config's buffer_init_steps is 0.
# Kept if, on both seeds, the return stays at or above 90 from its first 90 to 100k (the rule of
# rounds 3-6) and it reaches 90 in fewer steps than round 6's inherit on the same seed (44000 on
# seed 0, 40000 on seed 1); reported with the first summary (4k: jump start) and steps to 90
# beside round 6's inherit, single and singlenorm. If kept, its 5-seed run (seeds 10-14, 300k,
# as trainer_configs/grids/3dball_inherit.yaml) is declared in a grid of its own before it runs.
#   mlagents-modelreg experiment trainer_configs/grids/3dball_screen7_inheritobserved.yaml --results-dir <dir> \
#       --curves-dir docs/results/3dball/screen/runs
name: 3dball-screen7-inheritobserved
update_backend: mlagents
workers: 1
retries: 1
scenarios:
  3dball:
    methods: [inherit]
    seeds: [0, 1]
    source_steps: 120000
    target_steps: 100000
    summary_freq: 4000
    report_at: [24000, 48000, 72000, 100000]
    overrides: {new_input_statistics_steps: 4000}
    tag: observed
