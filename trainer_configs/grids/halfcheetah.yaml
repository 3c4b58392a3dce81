# halfcheetah -> halfcheetah more-sensor at the paper's budget: 1M steps, every method, 10 seeds.
# Days on a CPU machine.
#   mlagents-modelreg experiment trainer_configs/grids/halfcheetah.yaml
name: halfcheetah
update_backend: mlagents   # as the results in docs/results were trained (issue 34)
workers: 2
retries: 1
scenarios:
  halfcheetah:
    methods: [transfer, single, auxiliary, finetune, transfer_p, transfer_r, time_aligned]
    seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
    source_steps: 1000000
    target_steps: 1000000
    report_at: [200000, 500000, 1000000]
