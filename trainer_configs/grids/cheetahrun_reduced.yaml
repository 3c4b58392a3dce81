# cheetah-run -> cheetah-run pixels, reduced: transfer and single, 3 seeds, 20k steps each.
#   mlagents-modelreg experiment trainer_configs/grids/cheetahrun_reduced.yaml
name: cheetahrun-reduced
workers: 2
retries: 1
scenarios:
  cheetahrun:
    methods: [transfer, single]
    seeds: [0, 1, 2]
    source_steps: 20000
    target_steps: 20000
    report_at: [10000, 20000]
