# WITHDRAWN on 2026-12-25 (session 29), never run: its Hopper twin (hopper_screen_inheritwarmup.yaml)
# was dropped, and why is known (the regulariser alone moves the encoder in the warm-up,
# docs/results/hopper/README.md), so this would test the same flaw. The next warm-up screen holds
# the whole actor (hopper_screen_inheritholdactor.yaml). Kept as declared, for the record.
# Walker2d -> Walker2dMoreSensor, mode inherit with a critic warm-up (beyond the paper; issue 33),
# declared on 2026-12-24 (session 28) before its run. Why: the declared inherit run of this
# scenario starts at its source's return and falls once updates start while its critics' losses
# rise (5035 at 10k, then 3104, 1526 and 1373 at 20k-40k, Q1's loss 3.2 -> 8.2; docs/results/walker2d/README.md). critic_warmup_steps: 20000 lets only Q1, Q2 and V
# learn for the first 20000 update steps (10k-30k), the inherited policy acting unchanged, so that
# the policy's first updates follow critics fitted to this run's data. Nothing else changed
# (trainer_configs/Walker2dMoreSensor_inherit.yaml). One seed (0, the one source), 60k steps, which
# covers the fall and the recovery of the inherit run. Kept if every summary from 10k to 60k is
# at or above the declared threshold of this scenario (4021, 90% of the source's final return),
# where the inherit run was not; reported beside that run's first 60k. Its own results folder,
# the source restored from docs/results/walker2d/kept:
#   mlagents-modelreg experiment trainer_configs/grids/walker2d_screen_inheritwarmup.yaml --results-dir <dir> \
#       --curves-dir docs/results/walker2d/runs --keep-runs docs/results/walker2d/kept
name: walker2d-screen-inheritwarmup
workers: 1
retries: 1
scenarios:
  walker2d:
    methods: [inherit]
    seeds: [0]
    source_steps: 300000
    target_steps: 60000
    report_at: [20000, 40000, 60000]
    source_overrides: {save_replay_buffer: true}
    overrides: {save_replay_buffer: true, critic_warmup_steps: 20000}
    tag: warmup
