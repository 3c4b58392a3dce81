# Source task: 3DBall (8 observations), SAC + learned latent dynamics model.
# Train it first; the 3DBallHard target configs transfer from run id "3DBall-source":
#   mlagents-learn trainer_configs/3DBall.yaml --env=envs/3DBall --run-id=3DBall-source --no-graphics
# Settings follow the authors' ML-Agents fork (ycsun2017/ml-agents, config/sac_transfer/
# 3DBall.yaml and the source its transfer configs name, ball_sac_f8_enc-ac-cri_nolinear: latent
# 8, actor and critic encoders, a non-linear head): batch 64, buffer 300k, init_entcoef 0.5,
# hidden 64 x 2, steps_per_update 10, normalize true, time_horizon 1000. As in the fork's
# source branch, P and R are fitted (here on the stable copies of the actor's and V's
# encoders) while the encoders learn from SAC's losses alone: regularizer_weight 0. The
# paper's Algorithm 1 also regularises the source encoder; set regularizer_weight > 0 for
# that. max_steps is 120k instead of the fork's 300k: the stand-in's source is at the
# maximum return by 60-72k steps (5 seeds, docs/results/3dball/runs/3DBall-source-s*.csv).
# From ML-Agents' own config/sac/3DBall.yaml: learning rate 3e-4 constant, tau 0.005,
# gamma 0.99.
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
      regularizer_weight: 0.0
      latent_size: 8
      policy_head_layers: 2
      stable_encoder_interval: 100
      regularize_critic: true
    network_settings:
      normalize: true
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
    max_steps: 120000
