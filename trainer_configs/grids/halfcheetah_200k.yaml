# halfcheetah -> halfcheetah more-sensor at the paper's 200k report point (issue 9): transfer
# and single, 3 seeds, 300k-step sources (the paper states no source length; see
# docs/results/mujoco/authors-code-review.md), 200k-step targets. About 29 hours of training
# alone on a 2-core CPU machine as measured before 2026-12-18 (benchmarks/RESULTS.md: 430-514 s
# per 10k steps; 3 x 300k source + 6 x 200k target steps); the update, 83% of that, takes half
# the CPU time since (RESULTS.md, "Allocator"), so about 17 hours alone, 9-12 hours two at a
# time (projected, not yet measured on a whole run): run the same command again
# to go on (finished runs are skipped, a stopped one resumes from its last checkpoint; the
# replay buffers are saved with each checkpoint and when a run is stopped, so a resumed run goes
# on with its data).
#   mlagents-modelreg experiment trainer_configs/grids/halfcheetah_200k.yaml --results-dir <dir> \
#       --curves-dir docs/results/mujoco/runs
name: halfcheetah-200k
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
