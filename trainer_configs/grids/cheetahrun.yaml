# cheetah-run -> cheetah-run pixels (vec-to-pixel, SAC) at the paper's budget: 125k steps
# (500k environment steps with action repeat 4), transfer, single, auxiliary and
# time-aligned, 10 seeds.
#   mlagents-modelreg experiment trainer_configs/grids/cheetahrun.yaml
name: cheetahrun
workers: 2
retries: 1
scenarios:
  cheetahrun:
    methods: [transfer, single, auxiliary, time_aligned]
    seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
