# PettingZoo knights_archers_zombies: two behaviours served by one launcher, archers and
# knights, each trained by its own dqn_modelreg (6 discrete actions, 135 observations: 27
# entities x 5 values). Source task for a later transfer (e.g. to another observation method).
#   mlagents-learn trainer_configs/KnightsArchersZombies.yaml --env=envs/KnightsArchersZombies \
#       --run-id=KAZ-source --no-graphics
# Writes results/KAZ-source/KnightsArchersZombies_archer.onnx and ..._knight.onnx.
# Settings are a starting point (not tuned): rewards are sparse (1 per zombie killed), so
# exploration decays over 50000 steps; a step is one decision of one agent.
behaviors:
  KnightsArchersZombies_archer:
    trainer_type: dqn_modelreg
    hyperparameters:
      learning_rate: 0.0003
      batch_size: 128
      buffer_size: 50000
      buffer_init_steps: 1000
      steps_per_update: 4.0
      target_update_interval: 50
      double_dqn: true
      exploration_initial_eps: 1.0
      exploration_final_eps: 0.05
      exploration_steps: 50000
      mode: learn
      regularizer_weight: 1.0
      latent_size: 32
      policy_head_layers: 2
    network_settings:
      normalize: false
      hidden_units: 128
      num_layers: 2
    reward_signals:
      extrinsic:
        gamma: 0.99
        strength: 1.0
    keep_checkpoints: 5
    checkpoint_interval: 50000
    time_horizon: 64
    summary_freq: 5000
    max_steps: 500000
  KnightsArchersZombies_knight:
    trainer_type: dqn_modelreg
    hyperparameters:
      learning_rate: 0.0003
      batch_size: 128
      buffer_size: 50000
      buffer_init_steps: 1000
      steps_per_update: 4.0
      target_update_interval: 50
      double_dqn: true
      exploration_initial_eps: 1.0
      exploration_final_eps: 0.05
      exploration_steps: 50000
      mode: learn
      regularizer_weight: 1.0
      latent_size: 32
      policy_head_layers: 2
    network_settings:
      normalize: false
      hidden_units: 128
      num_layers: 2
    reward_signals:
      extrinsic:
        gamma: 0.99
        strength: 1.0
    keep_checkpoints: 5
    checkpoint_interval: 50000
    time_horizon: 64
    summary_freq: 5000
    max_steps: 500000
