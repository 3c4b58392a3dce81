# Is the 3DBallHard stand-in easier than Unity's because its ball rolls? Single on a variant
# whose ball slides (no friction), 3 seeds, 150k steps, against the single runs of 3dball.yaml
# (docs/results/3dball/unity-comparison.md, issue 9). About 25 minutes on a 2-core machine.
#   mlagents-modelreg experiment trainer_configs/grids/3dball_sliding.yaml --results-dir <dir> \
#       --curves-dir docs/results/3dball/runs
name: 3dball-sliding
update_backend: mlagents   # as the results in docs/results were trained (issue 34)
workers: 2
retries: 1
scenarios:
  3dball:
    methods: [single]
    seeds: [0, 1, 2]
    target_steps: 150000
    report_at: [60000, 96000, 120000, 150000]
    tag: sliding
    target_launcher: variants/sliding/3DBallHard
