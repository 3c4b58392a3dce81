# Target task: 3DBallHard (no ball velocity; 9 stacked frames as observations of 27 and 18).
# Baseline "Auxiliary": P and R learned from scratch in the target task (mode learn),
# regularising the encoder as in the source task; nothing is transferred.
#   mlagents-learn trainer_configs/3DBallHard_auxiliary.yaml --env=envs/3DBallHard --run-id=3DBallHard-auxiliary --no-graphics
# SAC settings are ML-Agents' own config/sac/3DBallHard.yaml.
behaviors:
  3DBallHard:
    trainer_type: sac_modelreg
    hyperparameters:
      learning_rate: 0.0003
      learning_rate_schedule: constant
      batch_size: 256
      buffer_size: 500000
      buffer_init_steps: 0
      tau: 0.005
      steps_per_update: 10.0
      save_replay_buffer: false
      init_entcoef: 1.0
      reward_signal_steps_per_update: 10.0
      mode: learn
      regularizer_weight: 10.0
      latent_size: 8
      policy_head_layers: 2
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
