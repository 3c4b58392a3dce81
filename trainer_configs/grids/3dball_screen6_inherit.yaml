# Round 6 of the "Transfer that pays" screen (issue 33; docs/results/3dball/README.md), declared
# on 2026-12-24 (session 27) before its runs. Same seeds (0, 1), sources (the shipped 3DBall
# source, 120k), budget (100k, summaries every 4k) and update path (mlagents) as rounds 1-5.
# New: mode inherit (trainer_configs/3DBallHard_inherit.yaml): every network of the source
# loaded, widened to 3DBallHard's observations (the newest frame's position delta and rotation
# take the source's columns; its velocity columns are dropped; the older frames start at weight
# 0), critics and entropy coefficient included. No pairs, no warm-up, no kickstarting. Two
# variants:
# - `inherit`: as the config (lambda 10 falling linearly to 0, the paper's 3DBallHard transfer);
# - `inheritfree` (3dball_screen6_inheritfree.yaml): lambda 0 (the widened source trained on
#   by SAC alone).
# Added before inheritfree's runs (inherit's were seen): if both are kept, the 5-seed grid takes
# the one with fewer steps to 90 over the two seeds, inherit on a tie.
# Kept if, on both seeds, the return stays at or above 90 from its first 90 to 100k (the rule of
# rounds 3-5); reported with the first summary (4k: jump start) and steps to 90 beside single's
# (round 1: 3DBallHard-single-s0/s1 of the same sources). Where this scenario's observation does
# not hold the source's velocity, a weaker start than on the more-sensor tasks is expected.
#   mlagents-modelreg experiment trainer_configs/grids/3dball_screen6_inherit.yaml --results-dir <dir> \
#       --curves-dir docs/results/3dball/screen/runs
name: 3dball-screen6-inherit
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
