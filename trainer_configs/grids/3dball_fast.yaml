# Issue 34, item 4: does the fast update path learn as ML-Agents' update path does? 3DBall ->
# 3DBallHard single and the paper's transfer with `update_backend: fast`, the same 5 seeds
# (10-14) and budget as trainer_configs/grids/3dball_reuse.yaml, whose single and transfer
# runs (the `mlagents` path, docs/results/3dball/reuse/runs) are the comparison. The transfer
# runs load the same sources (3DBall-source-s10..s14 of that grid, trained on the mlagents
# path), so that only the targets' update path differs. Declared on 2026-12-24 before the
# runs: no difference expected; reported with two-sided rank tests at 120k and over the run.
#   mlagents-modelreg experiment trainer_configs/grids/3dball_fast.yaml --results-dir <the 3dball_reuse results> --curves-dir docs/results/3dball/fast/runs
name: 3dball-fast
workers: 2
retries: 1
scenarios:
  3dball:
    methods: [single, transfer]
    seeds: [10, 11, 12, 13, 14]
    source_steps: 120000
    target_steps: 300000
    summary_freq: 6000
    report_at: [30000, 60000, 120000, 240000, 300000]
    overrides: {update_backend: fast}
    tag: fast
