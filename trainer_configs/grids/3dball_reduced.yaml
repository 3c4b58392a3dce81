# 3DBall -> 3DBallHard, reduced: transfer, single and time-aligned, 3 seeds, sources 60k
# and targets 150k steps; about an hour on a 2-core CPU machine (two runs at a time).
#   mlagents-modelreg experiment trainer_configs/grids/3dball_reduced.yaml
name: 3dball-reduced
update_backend: mlagents   # as the results in docs/results were trained (issue 34)
workers: 2
retries: 1
scenarios:
  3dball:
    methods: [transfer, single, time_aligned]
    seeds: [0, 1, 2]
    source_steps: 60000
    target_steps: 150000
    report_at: [60000, 96000, 120000, 150000]
