# Acrobot -> Acrobot pixels (vec-to-pixel, DQN) at the paper's budget: 500k target steps,
# transfer, single, auxiliary and time-aligned, 10 seeds.
#   mlagents-modelreg experiment trainer_configs/grids/acrobot.yaml
name: acrobot
workers: 2
retries: 1
scenarios:
  acrobot:
    methods: [transfer, single, auxiliary, time_aligned]
    seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
