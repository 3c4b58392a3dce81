# 3DBall -> 3DBallHard, reduced: transfer and single, 3 seeds, sources 60k and targets 150k
# steps; about 40 minutes on a 2-core CPU machine.
#   mlagents-modelreg experiment trainer_configs/grids/3dball_reduced.yaml
name: 3dball-reduced
workers: 2
retries: 1
scenarios:
  3dball:
    methods: [transfer, single]
    seeds: [0, 1, 2]
    source_steps: 60000
    target_steps: 150000
    report_at: [60000, 96000, 120000, 150000]
