behaviors:
  CartPoleV0:
    trainer_type: dqn_modelreg
    hyperparameters:
      learning_rate_schedule: constant
      batch_size: 128
      buffer_init_steps: 128
      steps_per_update: 1.0
      save_replay_buffer: false
      reward_signal_steps_per_update: 4
      mode: learn
      transfer_from: null
      regularizer_weight: 1.0
      regularizer_weight_schedule: constant
      latent_size: 16
      policy_head_layers: 1
      pixel_encoder: mlagents
      policy_head: mlagents
      model_learning_rate: null
      alignment_data: null
      alignment_epochs: 1000
      alignment_batch_size: 256
      transition_loss_normalization: none
      latent_moment_weight: 0.0
      binding_warmup_steps: 0
      update_backend: mlagents
      linear_kernel: auto
      model_loss: huber
      learning_rate: 0.001
      buffer_size: 10000
      target_update_interval: 10
      target_update_unit: episodes
      double_dqn: false
      exploration_initial_eps: 0.9
      exploration_final_eps: 0.05
      exploration_steps: 10000
      exploration_schedule: exponential
      exploration_decay: 200
      gradient_clip_norm: 0.0
      gradient_clip_value: 1.0
      model_loss_skip_terminal: true
      act_with_batch_statistics: false
      n_step: 1
      prioritized_replay: false
      prioritized_replay_alpha: 0.6
      prioritized_replay_beta: 0.4
      prioritized_replay_epsilon: 1.0e-06
    checkpoint_interval: 2000
    network_settings:
      normalize: false
      hidden_units: 32
      num_layers: 2
      vis_encode_type: simple
      memory: null
      goal_conditioning_type: hyper
      deterministic: false
    reward_signals:
      extrinsic:
        gamma: 0.999
        strength: 1.0
        network_settings:
          normalize: false
          hidden_units: 128
          num_layers: 2
          vis_encode_type: simple
          memory: null
          goal_conditioning_type: hyper
          deterministic: false
    init_path: null
    keep_checkpoints: 5
    even_checkpoints: false
    max_steps: 60000
    time_horizon: 1
    summary_freq: 2000
    threaded: false
    self_play: null
    behavioral_cloning: null
