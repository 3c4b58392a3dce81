# Hopper -> HopperMoreSensor, mode inherit with a critic warm-up that holds the whole actor (beyond
# the paper; issue 33), declared on 2026-12-25 (session 29) before its run. Why: the declared
# inherit run falls once updates start (1979 and 1983 at 10k and 20k, 1282 and 1177 at 30k and
# 40k) while its critics' losses rise; the critic warm-up screened next to it
# (hopper_screen_inheritwarmup.yaml) held the policy's head but let the regulariser alone move its
# encoder, which lost the policy (510 at 20k). Here `critic_warmup_holds_actor: true` holds the
# encoder too: from 10k to 30k only Q1, Q2 and V learn, the inherited actor exactly as loaded, then
# everything trains. Nothing else changed (trainer_configs/HopperMoreSensor_inherit.yaml, the same
# 20000-step warm-up as that screen). One seed (0, the one source), 60k steps.
# Rule (the previous screen's rule could not be met in its warm-up, where the held policy plays as
# at 10k, below 2154): kept if every summary from 20k to 60k is at least 90% of the 10k summary
# (the inherited policy's play before any update, 1979 on this seed: 1781) and the mean of the
# 20k-60k summaries is above the inherit run's (1995 = mean of 1983, 1282, 1177, 2463, 2072).
# Reported beside both runs' first 60k with Q1's loss and Binding/Explained Latent Change. If kept,
# Walker2dMoreSensor (seed 0, 60k) is declared next before a 200k run.
#   mlagents-modelreg experiment trainer_configs/grids/hopper_screen_inheritholdactor.yaml --results-dir <dir> \
#       --curves-dir docs/results/hopper/runs --keep-runs docs/results/hopper/kept
name: hopper-screen-inheritholdactor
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
    overrides: {save_replay_buffer: true, critic_warmup_steps: 20000, critic_warmup_holds_actor: true}
    tag: holdactor
