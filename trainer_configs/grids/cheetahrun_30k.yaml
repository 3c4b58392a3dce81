# cheetah-run -> cheetah-run pixels (vec-to-pixel, SAC), one seed first (issue 37): the source at
# the paper's 125k decisions (500k environment steps, action repeat 4), then single and the
# paper's transfer at 30k decisions (120k environment steps). 30k because of this machine: on a
# 2-core CPU machine, two at a time, a probe measured about 2 decisions/s for a CheetahRunPixels
# target once updates run (each update convolves 128 9x84x84 frames through the actor's and
# each critic's own encoder; 27/s for the vector source; 2026-12-24, the fast update path):
# 30k decisions take about 4.2 h, the paper's 125k about 17 h. At 111k environment steps the
# paper's figure (docs/results/paper/cheetah_run.csv) has transfer ahead already (495 vs single
# 378; the source 651). Source about 1.3 h; 10 run-hours in all, 5.5 h two at a time. Memory: a
# target's replay buffer holds 30k frames of 62.5 KiB, 1.8 GiB (the run says so at start).
# time_aligned_reuse is left out (untested on pixel targets with SAC; on CartPole pixels none
# of its screened settings carried the policy over, docs/results/cartpole/README.md).
# Declared on 2026-12-24 before any of these runs: reported are the steps to 90% of the
# source's own final return (the mean of its last five summaries), the returns at 10k, 20k and
# 30k, the first summary (2.5k: summaries every 2.5k steps here, against the configs' 5k, for
# a curve of 12 points) as the jump start, and the mean over the run.
# Run the same command again to go on (finished runs are skipped, a stopped one resumes from
# its checkpoint with its saved replay buffer):
#   mlagents-modelreg experiment trainer_configs/grids/cheetahrun_30k.yaml --results-dir <dir> \
#       --curves-dir docs/results/cheetahrun/runs --keep-runs docs/results/cheetahrun/kept
name: cheetahrun-30k
workers: 2
retries: 1
scenarios:
  cheetahrun:
    methods: [single, transfer]
    seeds: [0]
    source_steps: 125000
    target_steps: 30000
    report_at: [10000, 20000, 30000]
    summary_freq: 2500
    source_overrides: {save_replay_buffer: true}
    overrides: {save_replay_buffer: true}
