# Acrobot -> Acrobot pixels (vec-to-pixel, DQN), one seed first (issue 37): the source and the
# targets single and the paper's transfer at 250k steps each. The paper's figure
# (docs/results/paper/acrobot.csv) has transfer furthest ahead at 250k (-217 vs single -490,
# which has barely left the random policy's -500; 500k: -136 vs -367; the source -144 at 250k),
# and 250k fits this machine: on a 2-core CPU machine, two at a time, a probe measured about 21
# steps/s for an AcrobotPixels target (88 for the vector source; 2026-12-24, the fast update
# path): about 50 min for the source and 3.3 h per target, 7.5 run-hours, 4 h two at a time.
# Peak memory: source 0.6 GiB; a target's 100k-frame replay buffer adds about 1 GiB.
# time_aligned_reuse is left out: on CartPole pixels (DQN, the same kind of change) none of its
# screened settings carried the source's policy over (docs/results/cartpole/README.md).
# Declared on 2026-12-24 before any of these runs: reported are the steps to 90% of the
# source's own final return (the mean of its last five summaries), the returns at 50k, 100k,
# 150k, 200k and 250k, the mean over the first 25k (the jump start) and the mean over the run.
# Run the same command again to go on (finished runs are skipped, a stopped one resumes from
# its checkpoint with its saved replay buffer):
#   mlagents-modelreg experiment trainer_configs/grids/acrobot_250k.yaml --results-dir <dir> \
#       --curves-dir docs/results/acrobot/runs --keep-runs docs/results/acrobot/kept
name: acrobot-250k
workers: 2
retries: 1
scenarios:
  acrobot:
    methods: [single, transfer]
    seeds: [0]
    source_steps: 250000
    target_steps: 250000
    report_at: [50000, 100000, 150000, 200000, 250000]
    source_overrides: {save_replay_buffer: true}
    overrides: {save_replay_buffer: true}
