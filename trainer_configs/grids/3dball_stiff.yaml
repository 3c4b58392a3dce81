# Is the 3DBallHard stand-in easier than Unity's because of MuJoCo's soft contact? Single on a
# variant with a contact four times stiffer (4 MuJoCo steps per Unity physics step, time
# constant 0.01 s), 3 seeds, 150k steps, against the single runs of 3dball.yaml and the sliding
# ball of 3dball_sliding.yaml (docs/results/3dball/README.md, issue 9). About 30 minutes on a
# 2-core machine one run at a time (the 4 MuJoCo steps cost 0.82 ms per 12-area decision, the
# shipped physics 0.69 ms: the run time is the trainer's).
#   mlagents-modelreg experiment trainer_configs/grids/3dball_stiff.yaml --results-dir <dir> \
#       --curves-dir docs/results/3dball/runs
name: 3dball-stiff
update_backend: mlagents   # as the results in docs/results were trained (issue 34)
workers: 2
retries: 1
scenarios:
  3dball:
    methods: [single]
    seeds: [0, 1, 2]
    target_steps: 150000
    report_at: [60000, 96000, 120000, 150000]
    tag: stiff
    target_launcher: variants/stiff/3DBallHard
