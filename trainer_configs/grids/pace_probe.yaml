# Pace and memory probes of the paper scenarios that had never been trained here (issue 37):
# each source, then its transfer target, a few thousand steps past buffer_init_steps on the
# shipped configs and the default (fast) update path, one at a time beside one other training.
# Not a result: what the configs' "Time here" headers and the issue-37 grids' budgets come
# from (run 2026-12-24, about 25 min; CheetahRunPixels stopped at 1500 steps). Run it, then
# read each run's cost:
#   mlagents-modelreg experiment trainer_configs/grids/pace_probe.yaml --results-dir <dir> --workers 1
#   mlagents-modelreg inspect <dir>/hopper/Hopper-source-s0      # its "cost:" line
name: pace-probe
workers: 2
retries: 0
scenarios:
  hopper:
    methods: [transfer]
    seeds: [0]
    source_steps: 14000
    target_steps: 14000
    summary_freq: 1000
    report_at: [14000]
  walker2d:
    methods: [transfer]
    seeds: [0]
    source_steps: 14000
    target_steps: 14000
    summary_freq: 1000
    report_at: [14000]
  acrobot:
    methods: [transfer]
    seeds: [0]
    source_steps: 5000
    target_steps: 5000
    summary_freq: 500
    report_at: [5000]
  cheetahrun:
    methods: [transfer]
    seeds: [0]
    source_steps: 3000
    target_steps: 3000
    summary_freq: 500
    report_at: [3000]
