# Acrobot -> Acrobot pixels, reduced: transfer and single, 3 seeds, 50k steps each.
#   mlagents-modelreg experiment trainer_configs/grids/acrobot_reduced.yaml
name: acrobot-reduced
workers: 2
retries: 1
scenarios:
  acrobot:
    methods: [transfer, single]
    seeds: [0, 1, 2]
    source_steps: 50000
    target_steps: 50000
    report_at: [25000, 50000]
