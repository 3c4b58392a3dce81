# 3DBall -> 3DBallHard with the source trained as the paper's Algorithm 1 (its encoder
# regularised by the model, regularizer_weight 1, instead of the fork's 0) and the target's
# stop-gradient on phi(o') (detach_next_latent: true, this package's default). Compare with
# docs/results/3dball/runs/3DBallHard-{single,transferdetached}-s*.csv (same seeds and
# settings otherwise). `mlagents-modelreg inspect` rates such a source's model better
# (docs/commands.md, `inspect`: it explains about half of the change between latents, the fork's a quarter).
#   mlagents-modelreg experiment trainer_configs/grids/3dball_algorithm1.yaml
name: 3dball-algorithm1
update_backend: mlagents   # as the results in docs/results were trained (issue 34)
workers: 2
retries: 1
scenarios:
  3dball:
    methods: [transfer]
    seeds: [0, 1, 2]
    source_steps: 120000
    target_steps: 300000
    report_at: [60000, 84000, 96000, 108000, 120000, 240000, 300000]
    source_overrides: {regularizer_weight: 1.0}
    source_tag: alg1   # run ids of their own: 3DBall-sourcealg1-s*, 3DBallHard-transferalg1-s*,
    tag: alg1          # as the committed curves in docs/results/3dball/runs are named
    overrides: {detach_next_latent: true}
