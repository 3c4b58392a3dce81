# HalfCheetah -> HalfCheetahMoreSensor, time_aligned_reuse with SAC's entropy coefficient fixed
# at 0.2 (learn_entropy_coefficient: false, the fixed alpha of the paper's SAC and of the authors'
# MuJoCo code), everything else as trainer_configs/grids/halfcheetah_reuse.yaml. Declared on
# 2026-12-24 (session 25) before its runs; seed 0 ran in session 26 (8518 s; 9336 at 200k).
# Why: the time_aligned_reuse runs of that grid kept their sources' returns and did not improve
# in 200k steps, and their tuned alpha rose from 0.2 to 1.13-1.88 by 40k (single's: 0.03-0.26;
# docs/results/mujoco/README.md, "Transfer that pays"): a candidate cause beside kickstarting.
# A 3DBallHard screen cannot test it (there alpha falls: 0.018 -> 0.002-0.007), so this is the
# screen: the same seeds 0-2 and kept sources as the first grid, a follow-up on a cause seen in
# those seeds' runs (reported as that, not as a fresh test). Kept if, over the three seeds, the
# return at 200k is above the first grid's (8275) and every seed still reaches its own source's
# return within 20k steps. The kept sources hold no entropy coefficient (kept before commit
# c07fa02): with it fixed at init_entcoef 0.2 that makes no difference (the sources ended at
# 0.15-0.21). Reported as the first grid (steps to 7500, returns at 50k-200k, jump start).
#   mlagents-modelreg experiment trainer_configs/grids/halfcheetah_reuse_fixedalpha.yaml \
#       --results-dir <dir> --curves-dir docs/results/mujoco/runs --keep-runs docs/results/mujoco/kept
name: halfcheetah-reuse-fixedalpha
update_backend: mlagents   # as the first grid and its baselines (issue 34)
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
    overrides: {save_replay_buffer: true, learn_entropy_coefficient: false, init_entcoef: 0.2}
    tag: fixedalpha
