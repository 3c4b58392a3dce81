# Hopper -> HopperMoreSensor, mode inherit with kickstarting (beyond the paper; issue 33), declared
# on 2026-12-25 (session 29) before its run, beside hopper_screen_inheritholdactor.yaml (declared
# before this one, same session; neither's result was known). Why: the declared inherit run falls
# once updates start (1979 and 1983 at 10k and 20k, 1282 and 1177 at 30k and 40k, back to 2463 at
# 50k) while its critics' losses rise; the critics are trained on a buffer that holds only the
# inherited policy's own steps, and the policy follows them away. Kickstarting keeps it near the
# policy it inherited while the critics learn this run's data: KL(inherited policy || policy) on
# each batch, weight 10 (round 5's T and round 3's P) falling linearly to 0 over 30000 update
# steps (10k to 40k), so the 60k budget shows 20k after it ends (rounds 3-5 saw reuse runs fall
# within 4k of kickstarting's end). The critics learn from the first update; nothing else changed
# (trainer_configs/HopperMoreSensor_inherit.yaml). One seed (0, the one source), 60k steps.
# Rule (as the hold-actor screen's): kept if every summary from 20k to 60k is at least 90% of the
# 10k summary (the inherited policy before any update, 1979 on this seed: 1781) and the mean of the
# 20k-60k summaries is above the inherit run's (1995). Reported with Losses/Kickstart KL, Q1's
# loss and Binding/Explained Latent Change.
#   mlagents-modelreg experiment trainer_configs/grids/hopper_screen_inheritkick.yaml --results-dir <dir> \
#       --curves-dir docs/results/hopper/runs --keep-runs docs/results/hopper/kept
name: hopper-screen-inheritkick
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
    overrides: {save_replay_buffer: true, kickstart_weight: 10.0, kickstart_steps: 30000}
    tag: kick
