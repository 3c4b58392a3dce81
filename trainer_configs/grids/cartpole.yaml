# CartPole -> CartPole pixels (vec-to-pixel, DQN) as the paper's figure: 200 episodes of
# CartPole-v0, transfer, single, auxiliary and time-aligned, 10 seeds; sources also 200 episodes (the
# authors' pixel_cart.sh).
#   mlagents-modelreg experiment trainer_configs/grids/cartpole.yaml
name: cartpole
update_backend: mlagents   # as the results in docs/results were trained (issue 34)
workers: 2
retries: 1
scenarios:
  cartpole:
    methods: [transfer, single, auxiliary, time_aligned]
    seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
    report_at: [50, 100, 200]
