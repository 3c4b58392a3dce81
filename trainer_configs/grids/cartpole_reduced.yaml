# CartPole -> CartPole pixels, reduced: transfer and single, 3 seeds, 100 episodes; about an
# hour on a 2-core CPU machine.
#   mlagents-modelreg experiment trainer_configs/grids/cartpole_reduced.yaml
name: cartpole-reduced
update_backend: mlagents   # as the results in docs/results were trained (issue 34)
workers: 2
retries: 1
scenarios:
  cartpole:
    methods: [transfer, single]
    seeds: [0, 1, 2]
    report_at: [50, 100]
