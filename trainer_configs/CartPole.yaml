# Source task: CartPole from its 4 state variables, dqn_modelreg + learned latent model.
# Train it first; the CartPolePixels target configs transfer from run id "CartPole-source":
#   mlagents-learn trainer_configs/CartPole.yaml --env=envs/CartPole --run-id=CartPole-source --no-graphics
# DQN settings follow the paper's appendix (PyTorch DQN tutorial): Adam 1e-3, replay 10000,
# target network copied every 10 updates, epsilon 0.9 -> 0.05 (linear over 3000 steps; the
# tutorial decays it exponentially with a 1000-step constant); lambda 18 and latent size 16
# are the paper's. At this constant learning rate DQN reaches 500-step episodes but
# oscillates; for a policy to keep, add `learning_rate_schedule: linear` (decays to 0 at
# max_steps; 10-episode means of 480-486 in docs/results/README.md). The transfer
# experiments used this file as it is.
behaviors:
  CartPole:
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
      mode: learn
      regularizer_weight: 18.0
      latent_size: 16
      policy_head_layers: 2
    network_settings:
      normalize: false
      hidden_units: 64
      num_layers: 2
    reward_signals:
      extrinsic:
        gamma: 0.99
        strength: 1.0
    keep_checkpoints: 5
    checkpoint_interval: 20000
    time_horizon: 64
    summary_freq: 2000
    max_steps: 100000
