# Target task: HopperMoreSensor (91 observations: the source's 11, then MuJoCo's cinert and cvel).
# Beyond the paper: mode inherit. The new observation holds the source's 11 inputs in its
# first 11 columns (envs/HopperMoreSensor appends cinert and cvel after them), so every network
# of the Hopper-source run (actor, Q1, Q2, V, target V, the normalisers' statistics, the tuned
# entropy coefficient) is loaded, widened: the 80 new columns start at weight 0, and the run
# starts with the source's policy and critics; the frozen model regularises as in `transfer`
# (lambda 1). Needs the correspondence between old and new inputs, which the paper's setting
# does not give (docs/modes.md).
#   mlagents-learn trainer_configs/HopperMoreSensor_inherit.yaml --env=envs/HopperMoreSensor --run-id=HopperMoreSensor-inherit --no-graphics
# SAC settings are those of the source config Hopper.yaml (inherit needs the same networks).
# Time here: its declared 200k run (trainer_configs/grids/hopper_inherit_200k.yaml, 2026-12-24, a
# 2-core CPU machine, two trainings at a time, the fast update path) ran 34.5 steps/s once
# updates run, 1.49 GiB at its peak, so max_steps 1000000 takes about 8 h. Result (one seed):
# docs/results/hopper/README.md, "Mode inherit". The run prints its replay buffer's memory at
# start and records its steps/s and memory (Resources/ in TensorBoard).
behaviors:
  HopperMoreSensor:
    trainer_type: sac_modelreg
    hyperparameters:
      learning_rate: 0.0003
      learning_rate_schedule: constant
      batch_size: 256
      buffer_size: 1000000
      buffer_init_steps: 10000
      tau: 0.005
      steps_per_update: 1.0
      save_replay_buffer: false
      init_entcoef: 0.2
      reward_signal_steps_per_update: 1.0
      mode: inherit
      inherited_inputs:
        - {size: 11}
      transfer_from: Hopper-source
      regularizer_weight: 1.0
      latent_size: 256
      policy_head_layers: 2
    network_settings:
      normalize: true
      hidden_units: 256
      num_layers: 2
    reward_signals:
      extrinsic:
        gamma: 0.99
        strength: 1.0
    keep_checkpoints: 5
    checkpoint_interval: 20000
    time_horizon: 1000
    summary_freq: 10000
    max_steps: 1000000
