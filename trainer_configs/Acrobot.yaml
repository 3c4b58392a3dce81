# Source task: Acrobot from its 6 state variables, dqn_modelreg + learned latent model.
# Train it first; the AcrobotPixels target configs transfer from run id "Acrobot-source":
#   mlagents-learn trainer_configs/Acrobot.yaml --env=envs/Acrobot --run-id=Acrobot-source --no-graphics
# DQN settings follow the paper's appendix: Adam 1e-3, replay 100000, target network copied
# every 10 updates, prioritized replay (alpha 0.6, beta 0.4 -> 1, the common defaults; the
# paper does not give its own); lambda 5 and latent size 32 are the paper's.
# Time here: a probe of the Acrobot source config (2026-12-24, a 2-core CPU machine, two
# trainings at a time, the fast update path) ran 88.5 steps/s once updates run, so max_steps
# 1250000 takes about 3.9 h. trainer_configs/grids/acrobot_250k.yaml runs a budget that fits.
# The run prints its replay buffer's memory at start and records its steps/s and memory
# (Resources/ in TensorBoard).
behaviors:
  Acrobot:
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
      mode: learn
      regularizer_weight: 5.0
      latent_size: 32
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
    summary_freq: 10000
    max_steps: 1250000
