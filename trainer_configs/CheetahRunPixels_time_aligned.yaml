# Target task: CheetahRunPixels (cheetah-run seen through 84x84 colour frames, the last 3
# stacked: a 9 x 84 x 84 visual observation; actions repeated 4 times as in the source).
# Baseline "Time-aligned" (the paper's appendix, after Gupta et al. 2017): before training,
# the encoder is fitted to the source's latents at the same time steps of the source's
# episodes replayed with the same actions and seeds (alignment_data, written by
# `mlagents-modelreg align CheetahRun-source --source-env envs/CheetahRun --target-env envs/CheetahRunPixels --out ...`),
# 1000 batches of 256 pairs as the paper; then the same networks train as Single.
#   mlagents-learn trainer_configs/CheetahRunPixels_time_aligned.yaml --env=envs/CheetahRunPixels --run-id=CheetahRunPixels-time_aligned --no-graphics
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
      mode: time_aligned
      alignment_data: results/CheetahRun-source/alignment-CheetahRunPixels.npz
      alignment_epochs: 1000
      alignment_batch_size: 256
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
