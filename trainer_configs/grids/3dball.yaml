# 3DBall -> 3DBallHard (broken sensor) at the budget of the paper's figure: the target for 300k
# steps, every method, 10 seeds (the paper averages 10). Sources: 120k steps (the stand-in's
# source is at the top by 60-72k; see trainer_configs/3DBall.yaml).
#   mlagents-modelreg experiment trainer_configs/grids/3dball.yaml
name: 3dball
update_backend: mlagents   # as the results in docs/results were trained (issue 34)
workers: 2
retries: 1
scenarios:
  3dball:
    methods: [transfer, single, auxiliary, finetune, transfer_p, transfer_r, time_aligned]
    seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
    source_steps: 120000
    target_steps: 300000
    report_at: [60000, 96000, 120000, 240000, 300000]
