# Target task: Walker2dMoreSensor (Walker2d-v5 plus MuJoCo's cinert and cvel of every body,
# 145 observations instead of 17).
# Beyond the paper: mode time_aligned_reuse with the settings the 3DBallHard screen chose
# (docs/results/3dball/README.md, "Transfer that pays"): the actor's encoder fitted to paired
# source latents (alignment_data, written by
# `mlagents-modelreg align Walker2d-source --source-env envs/Walker2d --target-env envs/Walker2dMoreSensor --out ...`),
# 10000 batches of 256 pairs; the source's policy head and tuned entropy coefficient loaded and
# trained on (V has no latent here, so it learns anew, as Q1 and Q2); lambda 0; 10k steps of
# critic warm-up after buffer_init_steps; kickstarting at weight 10 falling to 0 at the end of
# the 1M budget (a 200k grid ends it at weight 8).
#   mlagents-learn trainer_configs/Walker2dMoreSensor_time_aligned_reuse.yaml --env=envs/Walker2dMoreSensor --run-id=Walker2dMoreSensor-time_aligned_reuse --no-graphics
# Not yet trained (declared on 2026-12-24 for trainer_configs/grids/walker2d_200k.yaml, unchanged
# from HalfCheetahMoreSensor_time_aligned_reuse.yaml, which reached a return of 7500 there in 10k
# steps against single's 80-130k: docs/results/mujoco/README.md).
# SAC settings are those of the source config Walker2d.yaml (the paper's; the header of
# HalfCheetahMoreSensor_single.yaml says how they differ from the authors' code).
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
      mode: time_aligned_reuse
      transfer_from: Walker2d-source
      alignment_data: results/Walker2d-source/alignment-Walker2dMoreSensor.npz
      alignment_epochs: 10000
      alignment_batch_size: 256
      regularizer_weight: 0.0
      critic_warmup_steps: 10000
      kickstart_weight: 10.0
      kickstart_steps: 980000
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
