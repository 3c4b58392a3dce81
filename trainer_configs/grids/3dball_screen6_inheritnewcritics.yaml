# The third file of round 6 (issue 33; the first, 3dball_screen6_inherit.yaml, says the round),
# declared on 2026-12-24 (session 27) after inherit's and inheritfree's runs, before its own.
# `inheritnewcritics`: inherit with its critics learned anew (inherit_critics: false), as a
# source kept without its critics allows (the HalfCheetah sources kept in docs/results/mujoco/kept
# hold only their model and policy), held while they learn as the shipped time_aligned_reuse
# holds its policy: a 10k critic warm-up and kickstarting at weight 10 falling to 0 over 90k (the
# 100k budget less the warm-up). Same seeds, sources, budget, update path and rule as inherit
# (kept if, on both seeds, the return stays at or above 90 from its first 90 to 100k); if kept,
# it is what a HalfCheetah grid of inherit would run on those kept sources (to be declared then).
#   mlagents-modelreg experiment trainer_configs/grids/3dball_screen6_inheritnewcritics.yaml \
#       --results-dir <dir> --curves-dir docs/results/3dball/screen/runs
name: 3dball-screen6-inheritnewcritics
update_backend: mlagents
workers: 1
retries: 1
scenarios:
  3dball:
    methods: [inherit]
    seeds: [0, 1]
    source_steps: 120000
    target_steps: 100000
    summary_freq: 4000
    report_at: [24000, 48000, 72000, 100000]
    overrides:
      inherit_critics: false
      critic_warmup_steps: 10000
      kickstart_weight: 10.0
      kickstart_steps: 90000
    tag: newcritics
