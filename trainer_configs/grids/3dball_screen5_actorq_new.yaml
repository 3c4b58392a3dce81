# Round 5 of the "Transfer that pays" screen (issue 33; docs/results/3dball/README.md, the screen
# table), declared on 2026-12-24 before its runs. Same seeds (0, 1) and budget (100k, summaries
# every 4k) as rounds 1-4, the update path they used (mlagents).
# What rounds 3-4 showed: with the source's policy carried over by pairs (time_aligned_reuse),
# full SAC loses it within 4-8k steps unless kickstarting holds it, and once kickstarting's
# weight reaches 0 it falls within 4k steps (N, P, R). Suspect: Q1 and Q2 are learned anew
# (ML-Agents' critics read the raw observations), and a policy that follows new critics leaves
# the source's. This round makes every critic a head on the actor's latent
# (`critics_read_actor_latent`, sources and targets), so the source's Q1, Q2 and V load with its
# policy and read the aligned encoder's latent:
# - S `actorqnokick` (3dball_screen5_actorq.yaml): time_aligned_reuse as shipped (10000 alignment batches,
#   lambda 0), the source's critics loaded, no critic warm-up, no kickstarting;
# - T `actorqkick` (3dball_screen5_actorq_kick.yaml): S + kickstarting, weight 10 falling to 0
#   over 50k (P's);
# - U `actorqnew` (this file): S's architecture with the critics learned
#   anew (reuse_q_heads and reuse_value_head false) and M's 10k critic warm-up: the control that
#   says whether the reuse or the architecture matters.
# Kept if, on both seeds, the return stays at or above 90 from its first 90 to 100k (where P and
# N fall to 0.4-0.5): then it goes to the 5-seed grid (seeds 10-14) beside single.
# Sources: the shipped 3DBall source (120k) with critics_read_actor_latent (regularize_critic off),
# tagged `actorq`; they are kept in docs/results/3dball/screen/kept so that T and U load them.
#   mlagents-modelreg experiment trainer_configs/grids/3dball_screen5_actorq_new.yaml --results-dir <dir> \
#       --curves-dir docs/results/3dball/screen/runs --keep-runs docs/results/3dball/screen/kept
name: 3dball-screen5-actorq-new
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
    source_overrides: {critics_read_actor_latent: true, regularize_critic: false}
    source_tag: actorq
    overrides:
      critics_read_actor_latent: true
      regularize_critic: false
      critic_warmup_steps: 10000
      reuse_q_heads: false
      reuse_value_head: false
      kickstart_weight: 0.0
      kickstart_steps: 0
    tag: actorqnew
