# Source task: CartPole from its 4 state variables, dqn_modelreg + learned latent model, as the
# authors ran the paper's Figure 3 (source_dqn.py, lambda 1: the script's default).
# Train it first; the CartPolePixels target configs transfer from run id "CartPole-source":
#   mlagents-learn trainer_configs/CartPole.yaml --env=envs/CartPoleV0 --run-id=CartPole-source --no-graphics
# Follows the authors' released code (umd-huang-lab/transfer_across_obs, transfer_dqn/
# source_dqn.py): Adam 1e-3, replay 10000, batch 128, one update per step from 128
# transitions, gamma 0.999, vanilla DQN target (double_dqn: false), target network copied
# every 10 episodes (after the 1st, 11th, 21st ...), epsilon 0.05 + 0.85 * exp(-t / 200)
# refreshed every step (time_horizon 1), gradients clamped element-wise to [-1, 1] (also the
# latent model's), Huber (SmoothL1, mean) TD and model losses, transitions into terminal
# states left out of the model losses, latent 16, hidden width 32 with one head layer,
# 200-step episodes (CartPole-v0 through envs/CartPoleV0).
# Cannot follow it: ML-Agents' LinearEncoder layers (the head and the encoder's MLP) use
# Swish, not ReLU, and ML-Agents' weight initialisation; the authors stop an episode at 202
# steps (t > 200), CartPole-v0 here at 200; they count epsilon's t per action, here per
# trainer step; runs stop by max_steps or by episode count (scripts/reproduce.py), the
# authors' after exactly 200 episodes.
# The encoder is ML-Agents' MLP of 2 layers of 32 (the authors': 2 ReLU layers of 32), then
# the latent layer and L2 normalisation. For 500-step episodes use --env=envs/CartPole with
# the behaviour renamed CartPole.
behaviors:
  CartPoleV0:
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
      mode: learn
      regularizer_weight: 1.0
      latent_size: 16
      policy_head_layers: 1
    network_settings:
      normalize: false
      hidden_units: 32
      num_layers: 2
    reward_signals:
      extrinsic:
        gamma: 0.999
        strength: 1.0
    keep_checkpoints: 5
    checkpoint_interval: 2000
    time_horizon: 1
    summary_freq: 2000
    max_steps: 40000
