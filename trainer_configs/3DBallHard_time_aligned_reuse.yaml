# Target task: 3DBallHard (no ball velocity; 9 stacked frames as observations of 27 and 18).
# Beyond the paper: mode time_aligned_reuse, the option to take when the game can emit the old
# and the new observations in the same episodes. Before training the actor's encoder is fitted
# to the source's latents at the same time steps (alignment_data, written by
# `mlagents-modelreg align 3DBall-source --source-env envs/3DBall --target-env envs/3DBallHard --out ...`),
# 10000 batches of 256 pairs; then the source's heads are loaded and trained on (policy head,
# V's head, entropy coefficient); for critic_warmup_steps the critics alone learn while the
# loaded policy acts; then SAC trains everything, with the KL divergence from the policy it
# began with added to the policy loss (kickstart_weight 10, falling linearly to 0 at the end
# of the budget).
#   mlagents-learn trainer_configs/3DBallHard_time_aligned_reuse.yaml --env=envs/3DBallHard --run-id=3DBallHard-time_aligned_reuse --no-graphics
# The values were chosen on the screen in docs/results/3dball/README.md ("Transfer that pays",
# seeds 0 and 1, 100k steps): 1000 alignment batches left the fit short (jump start 3.9 vs 50-100
# with 10000); the frozen model (lambda 10) pulled the aligned encoder away within 8k steps
# (lambda 0 here); without kickstarting full SAC lost the loaded policy within 4-8k steps, and
# with it the policy held for as long as the weight lasted. The other settings are those of
# 3DBallHard_transfer.yaml (the authors' fork, see there). Declared for the 5-seed runs
# (seeds 10-14) on 2026-12-24.
behaviors:
  3DBallHard:
    trainer_type: sac_modelreg
    hyperparameters:
      learning_rate: 0.0003
      learning_rate_schedule: constant
      batch_size: 64
      buffer_size: 300000
      buffer_init_steps: 0
      tau: 0.005
      steps_per_update: 10.0
      save_replay_buffer: false
      init_entcoef: 1.0
      reward_signal_steps_per_update: 10.0
      mode: time_aligned_reuse
      transfer_from: 3DBall-source
      alignment_data: results/3DBall-source/alignment-3DBallHard.npz
      alignment_epochs: 10000
      alignment_batch_size: 256
      regularizer_weight: 0.0
      latent_size: 8
      policy_head_layers: 2
      detach_next_latent: false
      binding_warmup_steps: 0
      critic_warmup_steps: 10000
      kickstart_weight: 10.0
      kickstart_steps: 290000
      regularize_critic: true
    network_settings:
      normalize: false
      hidden_units: 64
      num_layers: 2
    reward_signals:
      extrinsic:
        gamma: 0.99
        strength: 1.0
    keep_checkpoints: 5
    checkpoint_interval: 50000
    time_horizon: 1000
    summary_freq: 12000
    max_steps: 300000
