# Target task: Acrobot from pixels (150x150 frame down-sampled to 40x40, difference of two frames).
# Ablation: only the reward models transferred and frozen.
#   mlagents-learn trainer_configs/AcrobotPixels_transfer_r.yaml --env=envs/AcrobotPixels --run-id=AcrobotPixels-transfer_r --no-graphics
# Time here: a probe of the AcrobotPixels transfer config (2026-12-24, a 2-core CPU machine, two
# trainings at a time, the fast update path) ran 20.7 steps/s once updates run, so max_steps
# 1250000 takes about 16.8 h. trainer_configs/grids/acrobot_250k.yaml runs a budget that fits.
# The run prints its replay buffer's memory at start and records its steps/s and memory
# (Resources/ in TensorBoard).
behaviors:
  AcrobotPixels:
    trainer_type: dqn_modelreg
    hyperparameters:
      learning_rate: 0.001
      batch_size: 128
      buffer_size: 100000
      prioritized_replay: true
      buffer_init_steps: 500
      steps_per_update: 1.0
      target_update_interval: 10
      double_dqn: true
      exploration_initial_eps: 1.0
      exploration_final_eps: 0.05
      exploration_steps: 10000
      mode: transfer_reward
      transfer_from: Acrobot-source
      regularizer_weight: 5.0
      latent_size: 32
      policy_head_layers: 2
      pixel_encoder: paper
    network_settings:
      normalize: false
      hidden_units: 64
      num_layers: 1
    reward_signals:
      extrinsic:
        gamma: 0.99
        strength: 1.0
    keep_checkpoints: 5
    checkpoint_interval: 20000
    time_horizon: 64
    summary_freq: 10000
    max_steps: 1250000
