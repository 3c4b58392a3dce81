# "Transfer that pays" (issue 33) on 3DBall -> 3DBallHard: mode inherit, the variant round 6 of
# the screen kept (docs/results/3dball/README.md, round 6: both seeds at 100 from 40-44k to
# 100k; inheritfree, lambda 0, dropped: seed 0 fell to 51-67 after reaching 100), 5 seeds at
# the paper's 300k steps, seeds 10-14 (the screen chose on seeds 0 and 1) and their shipped
# 3DBall sources, as the time_aligned_reuse grid (3dball_reuse.yaml), whose single, transfer and
# time_aligned_reuse curves it is reported beside. Declared on 2026-12-24 (session 27) before
# its runs. Inherit needs the source's normalisation (normalize: true), which the other
# 3DBallHard configs do not have, so single with normalize: true is run too, the same seeds
# and budget (docs/results/3dball/screen/run_singlenorm.sh ... 300000 10 11 12 13 14, with
# CURVES=docs/results/3dball/reuse/runs SUMMARY_FREQ=6000). Reported: steps to 90, returns at
# 30k, 60k, 120k, 240k, 300k, the first 10% and the mean over the run, against both singles;
# the issue's target: at most half of single's steps to 90.
#   mlagents-modelreg experiment trainer_configs/grids/3dball_inherit.yaml --results-dir <dir> \
#       --curves-dir docs/results/3dball/reuse/runs --keep-runs docs/results/3dball/inherit/kept
name: 3dball-inherit
update_backend: mlagents   # as the results in docs/results were trained (issue 34)
workers: 1
retries: 1
scenarios:
  3dball:
    methods: [inherit]
    seeds: [10, 11, 12, 13, 14]
    source_steps: 120000
    target_steps: 300000
    summary_freq: 6000
    report_at: [30000, 60000, 120000, 240000, 300000]
