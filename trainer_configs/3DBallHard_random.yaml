# Target task: 3DBallHard (no ball velocity; 9 stacked frames as observations of 27 and 18).
# Ablation "random model": P, R and the action encoder initialised at random and frozen
# (mode random) regularise the encoders as the source's model does in transfer; nothing is
# transferred or learned in the model. Tells what the frozen model's content buys over its
# mere presence as a constraint.
#   mlagents-learn trainer_configs/3DBallHard_random.yaml --env=envs/3DBallHard --run-id=3DBallHard-random --no-graphics
# Settings follow the authors' ML-Agents fork (ycsun2017/ml-agents,
# config/sac_transfer/transfer/3DBallHard_transfer_<k>.yaml, trainer sac_transfer): batch 64,
# buffer 300k, init_entcoef 1.0, hidden 64 x 2, steps_per_update 10, time_horizon 1000, no
# observation normalisation, latent (feature_size) 8 with a 2-layer head, max_steps 300k, and
# for the regularised modes lambda (coeff) 10 falling linearly to 0 at max_steps, the gradient
# also into phi(o') (detach_next: false), and both the actor's and V's encoders regularised
# (encode_actor, encode_critic: true; the fork leaves Q1 and Q2 alone). Every method below
# uses the same networks (regularize_critic: true gives V its latent) so only the mode differs.
# From ML-Agents' own config/sac/3DBallHard.yaml (the fork's keys agree where both set one):
# learning rate 3e-4 constant, tau 0.005, gamma 0.99. Not matched: the fork's norm_reward and
# predict_delta: false (not read from its model code); its model_lr_schedule is moot for
# frozen models; its threaded: true (left off, ML-Agents' default: runs stay deterministic per
# seed, and a threaded run can abort at exit; docs/results/3dball/README.md).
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
      mode: random
      regularizer_weight: 10.0
      regularizer_weight_schedule: linear
      latent_size: 8
      policy_head_layers: 2
      detach_next_latent: false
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
