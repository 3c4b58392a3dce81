# Target task: CartPole from pixels (40x90 crop around the cart, difference of two frames).
# Ablation: only the reward models transferred and frozen.
#   mlagents-learn trainer_configs/CartPolePixels_transfer_r.yaml --env=envs/CartPolePixels --run-id=CartPolePixels-transfer_r --no-graphics
behaviors:
  CartPolePixels:
    trainer_type: dqn_modelreg
    hyperparameters:
      learning_rate: 0.001
      batch_size: 128
      buffer_size: 10000
      buffer_init_steps: 500
      steps_per_update: 1.0
      target_update_interval: 10
      double_dqn: true
      exploration_initial_eps: 0.9
      exploration_final_eps: 0.05
      exploration_steps: 3000
      mode: transfer_reward
      transfer_from: CartPole-source
      regularizer_weight: 18.0
      latent_size: 16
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
    summary_freq: 2000
    max_steps: 100000
