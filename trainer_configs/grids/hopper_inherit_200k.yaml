# hopper -> hopper more-sensor, mode inherit (beyond the paper; issue 33's variant that round 6
# of the 3DBallHard screen kept, docs/results/3dball/README.md), one seed, beside the grid
# trainer_configs/grids/hopper_200k.yaml whose source (seed 0, 300k) it transfers from and whose
# single, transfer and time_aligned_reuse it is reported with: trainer_configs/HopperMoreSensor_inherit.yaml
# unchanged (every network of the source widened to the 11 old inputs of the new observation,
# lambda 1) at 200k target steps. Declared on 2026-12-24 (session 27) before its run; reported as
# that grid (steps to 90% of the source's own final return, returns at 50k, 100k, 150k, 200k,
# the first 20k and the mean over the run). Its own results folder (a grid's folder holds one
# grid) with the source copied in, or restored from docs/results/hopper/kept once kept there.
#   mlagents-modelreg experiment trainer_configs/grids/hopper_inherit_200k.yaml --results-dir <dir> \
#       --curves-dir docs/results/hopper/runs --keep-runs docs/results/hopper/kept
name: hopper-inherit-200k
workers: 1
retries: 1
scenarios:
  hopper:
    methods: [inherit]
    seeds: [0]
    source_steps: 300000
    target_steps: 200000
    report_at: [50000, 100000, 150000, 200000]
    source_overrides: {save_replay_buffer: true}
    overrides: {save_replay_buffer: true}
