# Target task: 3DBallHard (no ball velocity; 9 stacked frames as observations of 27 and 18).
# Beyond the paper: mode transfer_reuse. As 3DBallHard_transfer.yaml (P, R and the action
# encoder from the 3DBall run, frozen, regularise a new encoder), and the source's heads are
# loaded and trained on: the policy head and action distribution, V's head (both runs give V a
# latent) and SAC's tuned entropy coefficient. Q1 and Q2 read the raw observations and learn
# anew. binding_warmup_steps: the regulariser alone trains the new encoders first;
# critic_warmup_steps: then the critics alone learn while the loaded policy acts.
#   mlagents-learn trainer_configs/3DBallHard_transfer_reuse.yaml --env=envs/3DBallHard --run-id=3DBallHard-transfer_reuse --no-graphics
# The settings below are those of 3DBallHard_transfer.yaml (the authors' fork, see there)
# plus the reuse keys; their values and what they were chosen on: docs/results/3dball/README.md
# ("Transfer that pays").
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
      mode: transfer_reuse
      transfer_from: 3DBall-source
      regularizer_weight: 10.0
      regularizer_weight_schedule: linear
      latent_size: 8
      policy_head_layers: 2
      detach_next_latent: false
      binding_warmup_steps: 10000
      critic_warmup_steps: 10000
      transition_loss_normalization: none
      latent_moment_weight: 0.0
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
