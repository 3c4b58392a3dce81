behaviors:
  HalfCheetah:
    trainer_type: sac_modelreg
    hyperparameters:
      learning_rate: 0.0003
      learning_rate_schedule: constant
      batch_size: 256
      buffer_size: 1000000
      buffer_init_steps: 10000
      tau: 0.005
      steps_per_update: 1.0
      save_replay_buffer: true
      init_entcoef: 0.2
      reward_signal_steps_per_update: 1.0
      mode: learn
      transfer_from: null
      regularizer_weight: 1.0
      regularizer_weight_schedule: constant
      model_loss: mse
      latent_size: 256
      policy_head_layers: 2
      pixel_encoder: mlagents
      policy_head: mlagents
      model_learning_rate: null
      alignment_data: null
      alignment_epochs: 1000
      alignment_batch_size: 256
      alignment_head_weight: 0.0
      transition_loss_normalization: none
      latent_moment_weight: 0.0
      binding_warmup_steps: 0
      inherited_inputs: null
      new_input_statistics_steps: 0
      kickstart_weight: 0.0
      kickstart_steps: 0
      update_backend: fast
      linear_kernel: auto
      stable_encoder_interval: 100
      detach_next_latent: true
      regularize_critic: false
      learn_entropy_coefficient: true
      critic_warmup_steps: 0
      latent_q_networks: false
      reuse_value_head: true
      reuse_q_heads: true
      reuse_entropy_coefficient: true
      inherit_critics: true
    checkpoint_interval: 20000
    network_settings:
      normalize: true
      hidden_units: 256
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
    max_steps: 300000
    time_horizon: 1000
    summary_freq: 10000
    threaded: false
    self_play: null
    behavioral_cloning: null
