# Round 5 of the "Transfer that pays" screen (issue 33; docs/results/3dball/README.md, the screen
# table), declared on 2026-12-24 before its runs. Same seeds (0, 1) and budget (100k, summaries
# every 4k) as rounds 1-4, the update path they used (mlagents).
# What rounds 3-4 showed: with the source's policy carried over by pairs (time_aligned_reuse),
# full SAC loses it within 4-8k steps unless kickstarting holds it, and once kickstarting's
# weight reaches 0 it falls within 4k steps (N, P, R). Suspect: Q1 and Q2 are learned anew
# (ML-Agents' Q networks read the raw observations through encoders without a latent), and a
# policy that follows new critics leaves the source's. A first try at this round, critics as
# heads on the actor's latent, was dropped before any target: its sources did not learn 3DBall
# (see the README). This round gives Q1 and Q2 a latent of their own (`latent_q_networks`,
# sources and targets; V has one with regularize_critic, as shipped): the source's Q and V heads
# load with its policy, and the pairs fit each target critic's encoder to the source critic's
# own latents:
# - S `latentqnokick` (3dball_screen5_latentq.yaml): time_aligned_reuse as shipped (10000
#   alignment batches, lambda 0), the source's critics loaded, no critic warm-up, no kickstarting;
# - T `latentqkick` (3dball_screen5_latentq_kick.yaml): S + kickstarting, weight 10 falling to 0
#   over 50k (P's);
# - U `latentqnew` (3dball_screen5_latentq_new.yaml): S with the critic heads learned anew
#   (reuse_q_heads, reuse_value_head false) and M's 10k critic warm-up: the control that says
#   whether the loaded heads or the architecture and the aligned critic encoders matter.
# Kept if, on both seeds, the return stays at or above 90 from its first 90 to 100k (where P and
# N fall to 0.4-0.5): then it goes to the 5-seed grid (seeds 10-14) beside single. Dropped
# before any target if the sources do not reach the shipped source's 100 by 120k.
# Sources: the shipped 3DBall source (120k) with latent_q_networks, tagged `latentq`, kept in
# docs/results/3dball/screen/kept so that every file of the round loads the same ones.
#   mlagents-modelreg experiment trainer_configs/grids/3dball_screen5_latentq_kick.yaml --results-dir <dir> \
#       --curves-dir docs/results/3dball/screen/runs --keep-runs docs/results/3dball/screen/kept
name: 3dball-screen5-latentq-kick
update_backend: mlagents
workers: 2
retries: 1
scenarios:
  3dball:
    methods: [time_aligned_reuse]
    seeds: [0, 1]
    source_steps: 120000
    target_steps: 100000
    summary_freq: 4000
    report_at: [24000, 48000, 72000, 100000]
    source_overrides: {latent_q_networks: true}
    source_tag: latentq
    overrides:
      latent_q_networks: true
      critic_warmup_steps: 0
      kickstart_weight: 10.0
      kickstart_steps: 50000
    tag: latentqkick
