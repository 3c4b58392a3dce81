# walker2d -> walker2d more-sensor, one seed first (issue 37): the source at 300k steps, then
# single, the paper's transfer and time_aligned_reuse (beyond the paper: what won on 3DBallHard
# and HalfCheetahMoreSensor, its config unchanged) at 200k target steps. The budget is
# HalfCheetah's and Hopper's (trainer_configs/grids/hopper_200k.yaml), for comparison and time;
# the paper's Walker2d figure (docs/results/paper/, the ablation figure) has transfer and single
# close at every point (200k: 2992 vs 3020; 500k: 3727 vs 3513), as its text says. On a 2-core
# CPU machine, two at a time, a probe measured 28-29 steps/s once updates run (source 28.3,
# transfer target 29.2; 2026-12-24, the fast update path): about 3 h for the source and 2 h
# per target, 9 run-hours, 5 h two at a time. Peak memory of a run about 0.8 GiB.
# Declared on 2026-12-24 before any of these runs: reported are the steps to 90% of the
# source's own final return (the mean of its last five summaries), the returns at 50k, 100k,
# 150k and 200k, the mean over the first 20k (the jump start) and the mean over the run.
# Run the same command again to go on (finished runs are skipped, a stopped one resumes from
# its checkpoint with its saved replay buffer):
#   mlagents-modelreg experiment trainer_configs/grids/walker2d_200k.yaml --results-dir <dir> \
#       --curves-dir docs/results/walker2d/runs --keep-runs docs/results/walker2d/kept
name: walker2d-200k
workers: 2
retries: 1
scenarios:
  walker2d:
    methods: [single, transfer, time_aligned_reuse]
    seeds: [0]
    source_steps: 300000
    target_steps: 200000
    report_at: [50000, 100000, 150000, 200000]
    source_overrides: {save_replay_buffer: true}
    overrides: {save_replay_buffer: true}
