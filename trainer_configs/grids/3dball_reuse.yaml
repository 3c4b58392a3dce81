# "Transfer that pays" (issue 33) on 3DBall -> 3DBallHard: the variant the screen kept
# (time_aligned_reuse as shipped: pairs fit the actor's encoder, the source's heads reused, a
# 10k-step critic warm-up, kickstarting over the run; docs/results/3dball/README.md) beside
# single and the paper's transfer, 5 seeds at the paper's 300k steps. Seeds 10-14: the screen
# chose on seeds 0 and 1, which are left out here. Declared on 2026-12-24 before the runs.
#   mlagents-modelreg experiment trainer_configs/grids/3dball_reuse.yaml --curves-dir docs/results/3dball/reuse/runs
name: 3dball-reuse
update_backend: mlagents   # as the results in docs/results were trained (issue 34)
workers: 2
retries: 1
scenarios:
  3dball:
    methods: [time_aligned_reuse, single, transfer]
    seeds: [10, 11, 12, 13, 14]
    source_steps: 120000
    target_steps: 300000
    summary_freq: 6000
    report_at: [30000, 60000, 120000, 240000, 300000]
