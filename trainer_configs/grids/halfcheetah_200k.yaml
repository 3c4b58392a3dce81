# halfcheetah -> halfcheetah more-sensor at the paper's 200k report point (issue 9): transfer
# and single, 3 seeds, 300k-step sources (the paper states no source length; see
# docs/results/mujoco/authors-code-review.md), 200k-step targets. About 30 run-hours: 15-20
# hours two at a time on a 2-core CPU machine, as sources finish before their targets
# (measured on 2026-12-18 two at a time: a 300k source 4.3 h at 500-525 s per 10k steps once
# its updates run, a target about 470 s per 10k, so 2.6 h per 200k). Run
# the same command again to go on (finished runs are skipped, a stopped one resumes from its
# last checkpoint; the replay buffers are saved with each checkpoint and when a run is
# stopped, so a resumed run goes on with its data):
#   mlagents-modelreg experiment trainer_configs/grids/halfcheetah_200k.yaml --results-dir <dir> \
#       --curves-dir docs/results/mujoco/runs --keep-runs docs/results/mujoco/kept
# Finished runs are kept in docs/results/mujoco/kept (commit them), so a fresh machine goes on
# with the rest; a run it does not finish starts from zero there. On a machine that lives
# about 3 hours, run one target at a time, which finishes (add `--workers 1 --only
# HalfCheetahMoreSensor-single-s0`, say); a source needs a machine that lives 4-5 hours.
name: halfcheetah-200k
update_backend: mlagents   # as the results in docs/results were trained (issue 34)
workers: 2
retries: 1
scenarios:
  halfcheetah:
    methods: [transfer, single]
    seeds: [0, 1, 2]
    source_steps: 300000
    target_steps: 200000
    report_at: [50000, 100000, 150000, 200000]
    source_overrides: {save_replay_buffer: true}
    overrides: {save_replay_buffer: true}
