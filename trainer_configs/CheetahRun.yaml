# Source task: dm_control cheetah-run from its state (17 observations, actions repeated 4
# times), SAC + learned latent dynamics model. Train it first; the CheetahRunPixels target
# configs transfer from run id "CheetahRun-source":
#   mlagents-learn trainer_configs/CheetahRun.yaml --env=envs/CheetahRun --run-id=CheetahRun-source --no-graphics
# SAC settings follow pytorch_sac_ae (the SAC the paper uses here): Adam 1e-3, batch 128,
# tau 0.01, initial temperature 0.1, 1024 hidden units; latent 50 and lambda 1 are the
# paper's. max_steps counts decisions: 125k decisions x 4 = the paper's 500k env steps.
# Time here: a probe of the CheetahRun source config (2026-12-24, a 2-core CPU machine, two
# trainings at a time, the fast update path) ran 27.0 steps/s once updates run, so max_steps
# 125000 takes about 1.3 h. trainer_configs/grids/cheetahrun_30k.yaml runs a budget that fits.
# The run prints its replay buffer's memory at start and records its steps/s and memory
# (Resources/ in TensorBoard).
behaviors:
  CheetahRun:
    trainer_type: sac_modelreg
    hyperparameters:
      learning_rate: 0.001
      learning_rate_schedule: constant
      batch_size: 128
      buffer_size: 1000000
      buffer_init_steps: 1000
      tau: 0.01
      steps_per_update: 1.0
      save_replay_buffer: false
      init_entcoef: 0.1
      reward_signal_steps_per_update: 1.0
      mode: learn
      regularizer_weight: 1.0
      latent_size: 50
      policy_head_layers: 2
      stable_encoder_interval: 100
    network_settings:
      normalize: true
      hidden_units: 1024
      num_layers: 1
    reward_signals:
      extrinsic:
        gamma: 0.99
        strength: 1.0
    keep_checkpoints: 5
    checkpoint_interval: 25000
    time_horizon: 250
    summary_freq: 5000
    max_steps: 125000
