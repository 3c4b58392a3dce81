# Source task: HalfCheetah (gymnasium HalfCheetah-v5, 17 observations), SAC + learned latent
# dynamics model. Train it first; the HalfCheetahMoreSensor target configs transfer from run id
# "HalfCheetah-source":
#   mlagents-learn trainer_configs/HalfCheetah.yaml --env=envs/HalfCheetah --run-id=HalfCheetah-source --no-graphics
# Settings are the paper's (appendix, pranz24's SAC): 2 x 256 hidden units for encoder and
# head, latent 256, lambda 1, Adam 3e-4, batch 256, 1M buffer and steps, one update per
# step, 10k initial steps (pranz24's start_steps; here the untrained policy acts).
# Not the authors' released MuJoCo code (transfer_sac/, reviewed in
# docs/results/mujoco/authors-code-review.md), which as released never trains the target's
# encoder (its optimizer holds the policy head only) and so cannot be the reference for the
# regulariser; where its settings differ and are kept here: observation normalisation on (theirs
# off), the entropy coefficient tuned by ML-Agents (theirs fixed at 0.2: set
# learn_entropy_coefficient: false to match), ML-Agents' V-network
# SAC with Swish layers, 10k initial steps of the untrained policy (theirs 1k random actions),
# the L2-normalised latent and two-layer head of the paper's text (theirs: a ReLU latent and a
# linear head), and returns of training episodes (theirs: one deterministic test episode every
# 1000 steps).
# The authors' source does not regularise its encoder: it fits P and R to it every 50k steps
# (here lambda 1 and a model step every update, as the paper's Algorithm 1).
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
      save_replay_buffer: false
      init_entcoef: 0.2
      reward_signal_steps_per_update: 1.0
      mode: learn
      regularizer_weight: 1.0
      latent_size: 256
      policy_head_layers: 2
      stable_encoder_interval: 100
    network_settings:
      normalize: true
      hidden_units: 256
      num_layers: 2
    reward_signals:
      extrinsic:
        gamma: 0.99
        strength: 1.0
    keep_checkpoints: 5
    checkpoint_interval: 20000
    time_horizon: 1000
    summary_freq: 10000
    max_steps: 1000000
