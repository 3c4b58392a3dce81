# Target task: CartPolePixelsV0 (a 40x90 cropped frame difference instead of CartPole's 4 numbers).
# Beyond the paper: mode time_aligned_reuse with dqn_modelreg: the Q-network's encoder fitted to
# paired source latents (alignment_data, written by
# `mlagents-modelreg align CartPole-source --source-env envs/CartPoleV0 --target-env envs/CartPolePixelsV0 --out ...`),
# then the source's Q head (the policy) loaded into the Q-network and its target network and
# trained on, lambda 0 (the 3DBallHard screen: the frozen model pulled an aligned encoder away).
# No kickstarting here (dqn_modelreg has it since 2026-12-24, `kickstart_weight`; not screened on
# CartPole, whose aligned Q head plays 10-30: docs/results/cartpole/README.md); DQN has no
# critic warm-up (its Q head is the policy). 1000 alignment batches as the paper (the conv
# encoder takes about 0.1 s a batch here). Screened since: docs/results/cartpole/README.md.
#   mlagents-learn trainer_configs/CartPolePixels_time_aligned_reuse.yaml --env=envs/CartPolePixelsV0 --run-id=CartPolePixels-time_aligned_reuse --no-graphics
# The DQN settings are those of CartPolePixels_transfer.yaml (the authors' CartPole code).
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
      mode: time_aligned_reuse
      transfer_from: CartPole-source
      alignment_data: results/CartPole-source/alignment-CartPolePixels.npz
      alignment_epochs: 1000
      alignment_batch_size: 256
      regularizer_weight: 0.0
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
