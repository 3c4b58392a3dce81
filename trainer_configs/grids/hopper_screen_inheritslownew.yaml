# Hopper -> HopperMoreSensor, mode inherit with the new inputs' first weights learning 10x slower
# (beyond the paper; issue 33), declared on 2026-12-25 (session 29) before its run. Why: in the
# hold-actor screen (hopper_screen_inheritholdactor.yaml) the critics fitted this run's data and
# the return still halved within 10k updates of the actor's first, while the 80 new inputs'
# first-layer weights, moved from 0 by Adam at about the learning rate per update, grew to add
# a signal of root mean square 0.37 beside the old inputs' 1.38 (docs/results/hopper/README.md,
# docs/results/hopper/new_input_share.py). `new_input_learning_rate_scale: 0.1` scales every
# update of those weights by 0.1 in every inherited network (actor, Q1, Q2, V), so the new
# inputs enter over about ten times as many updates. Nothing else changed
# (trainer_configs/HopperMoreSensor_inherit.yaml, no warm-up). One seed (0, the one source), 60k.
# Rule (as the hold-actor screen's): kept if every summary from 20k to 60k is at least 90% of the
# 10k summary (the inherited policy before any update, 1979 on this seed: 1781) and the mean of
# the 20k-60k summaries is above the inherit run's (1995). Reported with Q1's loss, the new
# inputs' share (new_input_share.py) and Binding/Explained Latent Change. If kept: Walker2d
# (seed 0, 60k, the same rule against its inherit run) and 3DBallHard (round 8, seeds 0 and 1,
# the rule of rounds 3-7) are declared next, before any multi-seed run.
#   mlagents-modelreg experiment trainer_configs/grids/hopper_screen_inheritslownew.yaml --results-dir <dir> \
#       --curves-dir docs/results/hopper/runs --keep-runs docs/results/hopper/kept
name: hopper-screen-inheritslownew
workers: 1
retries: 1
scenarios:
  hopper:
    methods: [inherit]
    seeds: [0]
    source_steps: 300000
    target_steps: 60000
    report_at: [20000, 40000, 60000]
    source_overrides: {save_replay_buffer: true}
    overrides: {save_replay_buffer: true, new_input_learning_rate_scale: 0.1}
    tag: slownew
