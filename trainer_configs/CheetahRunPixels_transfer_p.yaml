# Target task: CheetahRunPixels (cheetah-run seen through 84x84 colour frames, the last 3
# stacked: a 9 x 84 x 84 visual observation; actions repeated 4 times as in the source).
# Ablation: only the transition model P (with the action encoder) is transferred and
# frozen; the reward model is learned in the target task.
#   mlagents-learn trainer_configs/CheetahRunPixels_transfer_p.yaml --env=envs/CheetahRunPixels --run-id=CheetahRunPixels-transfer_p --no-graphics
# Pixel encoder: ML-Agents' nature_cnn (three convolutions, like pytorch_sac_ae's), then
# one 1024-unit layer; SAC settings as in CheetahRun.yaml.
# Time here: a probe of the CheetahRunPixels transfer config (2026-12-24, a 2-core CPU machine,
# two trainings at a time, the fast update path) ran 2 steps/s once updates run, so max_steps
# 125000 takes about 17.4 h; its replay buffer holds min(buffer_size, max_steps) = 125k frames
# of 62.5 KiB: 7.5 GiB, which this machine's ~21 GiB holds.
# trainer_configs/grids/cheetahrun_30k.yaml runs a budget that fits. The run prints its replay
# buffer's memory at start and records its steps/s and memory (Resources/ in TensorBoard).
behaviors:
  CheetahRunPixels:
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
      mode: transfer_transition
      transfer_from: CheetahRun-source
      regularizer_weight: 1.0
      latent_size: 50
      policy_head_layers: 2
    network_settings:
      normalize: false
      hidden_units: 1024
      num_layers: 1
      vis_encode_type: nature_cnn
    reward_signals:
      extrinsic:
        gamma: 0.99
        strength: 1.0
    keep_checkpoints: 5
    checkpoint_interval: 25000
    time_horizon: 250
    summary_freq: 5000
    max_steps: 125000
