# Target task: 3DBallHard (no ball velocity; 9 stacked frames as observations of 27 and 18).
# Beyond the paper: mode inherit. The newest frame of each stack is the source's position delta
# (3DBall's columns 2-4) and rotation (columns 0-1); the ball velocity (columns 5-7) has no
# column here, so its weights are dropped (the inherited networks act as if it were at its
# running mean) and every other column, the 8 older frames, starts at weight 0. Every network of
# the 3DBall-source run (actor, Q1, Q2, V, target V, normalisers, entropy coefficient) is loaded,
# widened so; the frozen model regularises as in 3DBallHard_transfer.yaml (lambda 10 falling
# linearly to 0). normalize: true as the source (inherit needs the source's networks; the other
# 3DBallHard configs, the fork's, have it off).
#   mlagents-learn trainer_configs/3DBallHard_inherit.yaml --env=envs/3DBallHard --run-id=3DBallHard-inherit --no-graphics
# Declared on 2026-12-24 (session 27) for the screen trainer_configs/grids/3dball_screen6_inherit.yaml.
behaviors:
  3DBallHard:
    trainer_type: sac_modelreg
    hyperparameters:
      learning_rate: 0.0003
      learning_rate_schedule: constant
      batch_size: 64
      buffer_size: 300000
      buffer_init_steps: 0
      tau: 0.005
      steps_per_update: 10.0
      save_replay_buffer: false
      init_entcoef: 1.0
      reward_signal_steps_per_update: 10.0
      mode: inherit
      transfer_from: 3DBall-source
      inherited_inputs:
        - {observation: 0, start: 24, source_start: 2, size: 3}
        - {observation: 1, start: 16, source_start: 0, size: 2}
      regularizer_weight: 10.0
      regularizer_weight_schedule: linear
      latent_size: 8
      policy_head_layers: 2
      detach_next_latent: false
      regularize_critic: true
    network_settings:
      normalize: true
      hidden_units: 64
      num_layers: 2
    reward_signals:
      extrinsic:
        gamma: 0.99
        strength: 1.0
    keep_checkpoints: 5
    checkpoint_interval: 50000
    time_horizon: 1000
    summary_freq: 12000
    max_steps: 300000
