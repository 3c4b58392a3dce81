# "Transfer that pays" (issue 33) on CartPole -> CartPolePixelsV0 with dqn_modelreg: the seventh
# CartPole screen's p20knobn (docs/results/cartpole/README.md, "Seventh screen"):
# time_aligned_reuse with 20000 pairs, policy distillation in the fit (alignment_head_weight 1,
# temperature 0.01), the encoder without BatchNorm (pixel_encoder mlagents, network_settings as
# shipped), epsilon 0.05 from the start. The screen dropped it by its declared rule (no jump
# start over the first 20 episodes: 16.4 and 9.9) but it was ahead of single at 100 episodes on
# both seeds (110.4 and 53.1 against single's 42.0 [35.9, 48.1]): this grid tests that, the
# issue's own CartPole target, on the seeds 10-19 the screens did not use, from the kept
# sources of cartpole_reuse.yaml. Chosen after seeing seeds 0 and 1 (said so wherever it is
# reported). Declared on 2026-12-24 (session 26) before the runs. Target met if the mean
# return at 100 episodes is above single's (CartPolePixelsV0-singlererun, seeds 0-9) with a
# one-sided rank-test p < 0.05; also reported: @50, @200, the run's mean, the first 20.
# About 3 min of pairs and 6-8 min of training a target, one training beside another:
#   mlagents-modelreg experiment trainer_configs/grids/cartpole_reuse_p20knobn.yaml \
#       --results-dir <dir> --curves-dir docs/results/cartpole/reuse/runs \
#       --keep-runs docs/results/cartpole/kept
name: cartpole-reuse-p20knobn
update_backend: mlagents   # as the single runs it is compared with (issue 34)
workers: 1
retries: 1
scenarios:
  cartpole:
    methods: [time_aligned_reuse]
    seeds: [10, 11, 12, 13, 14, 15, 16, 17, 18, 19]
    report_at: [50, 100, 200]
    alignment_pairs: 20000
    overrides:
      exploration_initial_eps: 0.05
      alignment_head_weight: 1.0
      pixel_encoder: mlagents
      act_with_batch_statistics: false
    tag: p20knobn
