# Target task: Walker2dMoreSensor (Walker2d-v5 plus MuJoCo's cinert and cvel of every body,
# 145 observations instead of 17).
# Ablation: only the reward model R (with the action encoder) is transferred and
# frozen; the transition model is learned in the target task.
#   mlagents-learn trainer_configs/Walker2dMoreSensor_transfer_r.yaml --env=envs/Walker2dMoreSensor --run-id=Walker2dMoreSensor-transfer_r --no-graphics
# SAC settings are those of the source config Walker2d.yaml (the paper's).
# Time here: a probe of the Walker2dMoreSensor transfer config (2026-12-24, a 2-core CPU
# machine, two trainings at a time, the fast update path) ran 29.2 steps/s once updates run, so
# max_steps 1000000 takes about 9.5 h. trainer_configs/grids/walker2d_200k.yaml runs a budget
# that fits. The run prints its replay buffer's memory at start and records its steps/s and
# memory (Resources/ in TensorBoard).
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
      mode: transfer_reward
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
