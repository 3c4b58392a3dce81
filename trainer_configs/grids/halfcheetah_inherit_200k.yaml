# halfcheetah -> halfcheetah more-sensor, mode inherit (beyond the paper; issue 33's variant that
# round 6 of the 3DBallHard screen kept and its 5-seed run confirmed, docs/results/3dball/README.md),
# seeds 0, 1, 2: trainer_configs/HalfCheetahMoreSensor_inherit.yaml unchanged (every network of the
# source widened to the 17 old inputs of the new observation, lambda 1) at 200k target steps.
# Declared on 2026-12-24 (session 28) before any of its runs.
# Why new sources: the kept 300k sources of trainer_configs/grids/halfcheetah_200k.yaml hold only
# the model and the policy (kept before the critics were kept), and inherit loads the critics too
# (learning them anew was dropped on 3DBallHard, round 6). So each seed's source is trained again,
# as before (HalfCheetah.yaml, 300k), on the default update path (`fast`, shown to learn as
# ML-Agents' own, issue 34), under run ids of its own (source_tag) so the kept ones stay as they are.
# Reported against the committed single and transfer runs of seeds 0-2 (halfcheetah_200k.yaml)
# and time_aligned_reuse (halfcheetah_reuse.yaml), as that grid was: steps to 7500 (its declared
# threshold) and to 90% of each seed's own source's final return (mean of its last five
# summaries), returns at 50k, 100k, 150k, 200k, the first 20k (jump start), the mean over the run,
# the one-sided rank test against single. About 2.5 h per source and 1.8 h per target here.
#   mlagents-modelreg experiment trainer_configs/grids/halfcheetah_inherit_200k.yaml --results-dir <dir> \
#       --curves-dir docs/results/mujoco/runs --keep-runs docs/results/mujoco/kept
name: halfcheetah-inherit-200k
workers: 1
retries: 1
scenarios:
  halfcheetah:
    methods: [inherit]
    seeds: [0, 1, 2]
    source_steps: 300000
    target_steps: 200000
    report_at: [50000, 100000, 150000, 200000]
    source_overrides: {save_replay_buffer: true}
    source_tag: critics
    overrides: {save_replay_buffer: true}
