# Target task: Walker2dMoreSensor (145 observations: the source's 17, then MuJoCo's cinert and cvel).
# Beyond the paper: mode inherit. The new observation holds the source's 17 inputs in its
# first 17 columns (envs/Walker2dMoreSensor appends cinert and cvel after them), so every network
# of the Walker2d-source run (actor, Q1, Q2, V, target V, the normalisers' statistics, the tuned
# entropy coefficient) is loaded, widened: the 128 new columns start at weight 0, and the run
# starts with the source's policy and critics; the frozen model regularises as in `transfer`
# (lambda 1). Needs the correspondence between old and new inputs, which the paper's setting
# does not give (docs/modes.md).
#   mlagents-learn trainer_configs/Walker2dMoreSensor_inherit.yaml --env=envs/Walker2dMoreSensor --run-id=Walker2dMoreSensor-inherit --no-graphics
# SAC settings are those of the source config Walker2d.yaml (inherit needs the same networks).
# Not yet trained (added 2026-12-24, session 27).
behaviors:
  Walker2dMoreSensor:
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
        - {size: 17}
      transfer_from: Walker2d-source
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
