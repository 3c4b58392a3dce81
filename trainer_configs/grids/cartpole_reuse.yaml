# "Transfer that pays" (issue 33) on CartPole -> CartPolePixelsV0 with dqn_modelreg: the variant
# the third CartPole screen kept (docs/results/cartpole/README.md, "Third screen"):
# time_aligned_reuse as shipped (1000 alignment batches, lambda 0, the source's Q head loaded)
# acting with epsilon 0.05 from the start (tag eps005). 10 seeds, 200 episodes, against the
# committed single runs (CartPolePixelsV0-singlererun, seeds 0-9, the same update path).
# Seeds 10-19: the screens chose on seeds 0 and 1, which are left out here; new sources
# (the shipped CartPole config, 200 episodes), kept so that later grids on these seeds (other
# variants) load the same sources. Declared on 2026-12-24 before the runs; about 9 min a source
# and 6 min a target, two trainings at a time. Run the same command again to go on:
#   mlagents-modelreg experiment trainer_configs/grids/cartpole_reuse.yaml --results-dir <dir> \
#       --curves-dir docs/results/cartpole/reuse/runs --keep-runs docs/results/cartpole/kept
name: cartpole-reuse
update_backend: mlagents   # as the single runs it is compared with (issue 34)
workers: 2
retries: 1
scenarios:
  cartpole:
    methods: [time_aligned_reuse]
    seeds: [10, 11, 12, 13, 14, 15, 16, 17, 18, 19]
    report_at: [50, 100, 200]
    overrides: {exploration_initial_eps: 0.05}
    tag: eps005
