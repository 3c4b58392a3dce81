behaviors:
  3DBall:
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
      init_entcoef: 0.5
      reward_signal_steps_per_update: 10.0
      mode: learn
      transfer_from: null
      regularizer_weight: 0.0
      regularizer_weight_schedule: constant
      model_loss: mse
      latent_size: 8
      policy_head_layers: 2
      pixel_encoder: mlagents
      policy_head: mlagents
      model_learning_rate: null
      alignment_data: null
      alignment_epochs: 1000
      alignment_batch_size: 256
      transition_loss_normalization: none
      latent_moment_weight: 0.0
      binding_warmup_steps: 0
      stable_encoder_interval: 100
      detach_next_latent: true
      regularize_critic: true
      learn_entropy_coefficient: true
      critic_warmup_steps: 0
      reuse_value_head: true
      reuse_entropy_coefficient: true
      kickstart_weight: 0.0
      kickstart_steps: 0
    checkpoint_interval: 50000
    network_settings:
      normalize: true
      hidden_units: 64
      num_layers: 2
      vis_encode_type: simple
      memory: null
      goal_conditioning_type: hyper
      deterministic: false
    reward_signals:
      extrinsic:
        gamma: 0.99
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
    max_steps: 120000
    time_horizon: 1000
    summary_freq: 6000
    threaded: false
    self_play: null
    behavioral_cloning: null
