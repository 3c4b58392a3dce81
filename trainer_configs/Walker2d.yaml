# Source task: Walker2d (gymnasium Walker2d-v5, 17 observations), SAC + learned latent
# dynamics model. Train it first; the Walker2dMoreSensor target configs transfer from run id
# "Walker2d-source":
#   mlagents-learn trainer_configs/Walker2d.yaml --env=envs/Walker2d --run-id=Walker2d-source --no-graphics
# Settings are the paper's (appendix, pranz24's SAC): 2 x 256 hidden units for encoder and
# head, latent 256, lambda 1, Adam 3e-4, batch 256, 1M buffer and steps, one update per
# step, 10k initial steps (pranz24's start_steps; here the untrained policy acts).
# Time here: a probe of the Walker2d source config (2026-12-24, a 2-core CPU machine, two
# trainings at a time, the fast update path) ran 28.3 steps/s once updates run, so max_steps
# 1000000 takes about 9.8 h. trainer_configs/grids/walker2d_200k.yaml runs a budget that fits.
# The run prints its replay buffer's memory at start and records its steps/s and memory
# (Resources/ in TensorBoard).
behaviors:
  Walker2d:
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
      mode: learn
      regularizer_weight: 1.0
      latent_size: 256
      policy_head_layers: 2
      stable_encoder_interval: 100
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
