# HalfCheetah -> HalfCheetahMoreSensor transfer with lambda 256 (the paper's MuJoCo value is 1),
# declared on 2026-12-18 before it ran: `mlagents-modelreg inspect` found that at lambda 1 the
# frozen source model explains only 10-12% of the target encoder's latent change (88-91% of
# the source's own; docs/results/mujoco/README.md). This run asks whether a stronger pull
# binds the encoder and changes the return. 256 gives L_P the weight of a sum over the 256
# latent dimensions instead of a mean (L_R, one number, is scaled 256x too): the authors' code
# takes the mean, but of latents that are not L2-normalised (ReLU outputs), so its lambda 1
# pulls on a larger scale than ours on unit-norm latents (authors-code-review.md, model-loss row). One seed (0), compared with the 200k grid's
# transfer-s0 and single-s0 (same seed and settings otherwise), reported whatever it shows.
# Its source is the 200k grid's source s0, taken from the kept copy (no source is trained):
#   mlagents-modelreg experiment trainer_configs/grids/halfcheetah_lambda256.yaml --results-dir <dir> \
#       --curves-dir docs/results/mujoco/runs --keep-runs docs/results/mujoco/kept
# About 2.5-2.8 h on the 2-core CPU machine.
name: halfcheetah-lambda256
update_backend: mlagents   # as the results in docs/results were trained (issue 34)
workers: 1
retries: 1
scenarios:
  halfcheetah:
    methods: [transfer]
    seeds: [0]
    source_steps: 300000
    target_steps: 200000
    report_at: [50000, 100000, 150000, 200000]
    source_overrides: {save_replay_buffer: true}
    overrides: {save_replay_buffer: true, regularizer_weight: 256.0}
    tag: lambda256
