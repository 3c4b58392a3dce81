# Target task: CartPole from pixels (40x90 crop around the cart, difference of two frames).
# The paper's method: the latent model of the state-based run, frozen, regularises a
# fresh pixel encoder (Algorithm 2; the authors' `-transfer`).
#   mlagents-learn trainer_configs/CartPolePixels_transfer.yaml --env=envs/CartPolePixelsV0 --run-id=CartPolePixels-transfer --no-graphics
# Follows the authors' released code (umd-huang-lab/transfer_across_obs, transfer_dqn/
# pixel_dqn.py and pixel_cart.sh): Adam 1e-3, replay 10000, batch 128, one update per step
# from 128 transitions, gamma 0.999, vanilla DQN target (double_dqn: false), target network
# copied every 10 episodes (after the 1st, 11th, 21st ...), epsilon 0.05 + 0.85 * exp(-t /
# 200) refreshed every step (time_horizon 1), gradients clamped element-wise to [-1, 1]
# (also the latent model's), Huber (SmoothL1, mean) TD and model losses, transitions into
# terminal states left out of the model losses, latent 16, hidden width 32 with one head
# layer, 200-step episodes (CartPole-v0 through envs/CartPolePixelsV0).
# Not followed: the head is ML-Agents' (LinearEncoder: Swish, not ReLU, and ML-Agents'
# weight initialisation; the pixel encoder's convolutions and its Linear to the latent keep
# torch's defaults, as the authors'). `policy_head: paper` gives the authors' ReLU head with
# torch's initialisation; it is kept off here until its 10-seed runs are in docs/results.
# Also not followed: the authors stop an episode at 202 steps (t > 200), CartPole-v0 here at
# 200; they count epsilon's t per action, here per trainer step; runs stop by max_steps or
# by episode count (scripts/reproduce.py), the authors' after exactly 200 episodes.
# The pixel encoder is the authors' (pixel_dqn.py): conv(5x5, stride 2) -> BatchNorm -> ReLU
# three times (16, 32, 32 channels), one Linear to the latent, L2 normalisation; the online
# network trains in train mode, the target network runs in eval mode, and actions are chosen
# in train mode as the authors' select_action (act_with_batch_statistics: true; the exported
# .onnx acts with the running statistics). num_layers is unused with images only.
behaviors:
  CartPolePixelsV0:
    trainer_type: dqn_modelreg
    hyperparameters:
      learning_rate: 0.001
      batch_size: 128
      buffer_size: 10000
      buffer_init_steps: 128
      steps_per_update: 1.0
      target_update_interval: 10
      target_update_unit: episodes
      double_dqn: false
      exploration_schedule: exponential
      exploration_initial_eps: 0.9
      exploration_final_eps: 0.05
      exploration_decay: 200
      gradient_clip_norm: 0.0
      gradient_clip_value: 1.0
      model_loss: huber
      model_loss_skip_terminal: true
      act_with_batch_statistics: true
      mode: transfer
      transfer_from: CartPole-source
      regularizer_weight: 18.0
      latent_size: 16
      policy_head_layers: 1
      pixel_encoder: paper
    network_settings:
      normalize: false
      hidden_units: 32
      num_layers: 1
    reward_signals:
      extrinsic:
        gamma: 0.999
        strength: 1.0
    keep_checkpoints: 5
    checkpoint_interval: 2000
    time_horizon: 1
    summary_freq: 2000
    max_steps: 60000
