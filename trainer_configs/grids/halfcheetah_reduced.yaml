# halfcheetah -> halfcheetah more-sensor, reduced: transfer and single, 3 seeds, 50k steps each (sources
# included); a few hours on a 2-core CPU machine (SAC updates at about 25/s).
#   mlagents-modelreg experiment trainer_configs/grids/halfcheetah_reduced.yaml
name: halfcheetah-reduced
update_backend: mlagents   # as the results in docs/results were trained (issue 34)
workers: 2
retries: 1
scenarios:
  halfcheetah:
    methods: [transfer, single]
    seeds: [0, 1, 2]
    source_steps: 50000
    target_steps: 50000
    report_at: [25000, 50000]
