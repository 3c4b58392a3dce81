# HalfCheetah -> HalfCheetahMoreSensor with the variant the 3DBallHard screen kept
# (time_aligned_reuse, docs/results/3dball/README.md), seeds 0-2 at 200k target steps, from the
# kept 300k sources (docs/results/mujoco/kept), beside the committed transfer and single runs
# of the same seeds (docs/results/mujoco/runs). Declared on 2026-12-24, not yet run: about 2.6 h
# per target two at a time (the 200k targets' pace). Run the same command again to go on:
#   mlagents-modelreg experiment trainer_configs/grids/halfcheetah_reuse.yaml --results-dir <dir> \
#       --curves-dir docs/results/mujoco/runs --keep-runs docs/results/mujoco/kept
# Steps to a return of 7500 are reported (declared 2026-12-24 before any target finished: 90% of
# the three sources' mean final return, (9219 + 9020 + 6854) / 3 = 8364), beside the returns at
# 50k, 100k, 150k and 200k and the mean over the first 20k steps (the jump start).
name: halfcheetah-reuse
update_backend: mlagents   # as the results in docs/results were trained (issue 34)
workers: 2
retries: 1
scenarios:
  halfcheetah:
    methods: [time_aligned_reuse]
    seeds: [0, 1, 2]
    source_steps: 300000
    target_steps: 200000
    report_at: [50000, 100000, 150000, 200000]
    source_overrides: {save_replay_buffer: true}
    overrides: {save_replay_buffer: true}
