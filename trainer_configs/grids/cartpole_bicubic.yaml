# Does the authors' bicubic resize of the CartPole crop (envs/variants/bicubic, issue 8) make
# the from-scratch pixel learner reach the paper's level (63.1 at 200 episodes)? Single, 10
# seeds, 200 episodes, against the single runs of cartpole.yaml. About 2.5 hours on a 2-core
# machine, two runs at a time.
#   mlagents-modelreg experiment trainer_configs/grids/cartpole_bicubic.yaml --results-dir <dir> \
#       --curves-dir docs/results/cartpole/runs
name: cartpole-bicubic
update_backend: mlagents   # as the results in docs/results were trained (issue 34)
workers: 2
retries: 1
scenarios:
  cartpole:
    methods: [single]
    seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
    report_at: [50, 100, 200]
    tag: bicubic
    target_launcher: variants/bicubic/CartPolePixelsV0
