# Source task: 3DBall (8 observations), SAC + learned latent dynamics model.
# Train it first; the 3DBallHard target configs transfer from run id "3DBall-source":
#   mlagents-learn trainer_configs/3DBall.yaml --env=envs/3DBall --run-id=3DBall-source --no-graphics
# SAC settings are ML-Agents' own config/sac/3DBall.yaml; lambda and latent size are the paper's.
behaviors:
  3DBall:
    trainer_type: sac_modelreg
    hyperparameters:
      learning_rate: 0.0003
      learning_rate_schedule: constant
      batch_size: 64
      buffer_size: 200000
      buffer_init_steps: 0
      tau: 0.005
      steps_per_update: 10.0
      save_replay_buffer: false
      init_entcoef: 0.5
      reward_signal_steps_per_update: 10.0
      mode: learn
      regularizer_weight: 10.0
      latent_size: 8
      policy_head_layers: 2
      stable_encoder_interval: 100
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
    max_steps: 200000
