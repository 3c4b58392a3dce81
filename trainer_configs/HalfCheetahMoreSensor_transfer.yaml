# Target task: HalfCheetahMoreSensor (HalfCheetah-v5 plus MuJoCo's cinert and cvel of every body,
# 145 observations instead of 17).
# The paper's method: P, R and the action encoder of the HalfCheetah-source run, frozen,
# regularise a fresh encoder of the 145 observations (Algorithm 2).
#   mlagents-learn trainer_configs/HalfCheetahMoreSensor_transfer.yaml --env=envs/HalfCheetahMoreSensor --run-id=HalfCheetahMoreSensor-transfer --no-graphics
# SAC settings are those of the source config HalfCheetah.yaml (the paper's).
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
behaviors:
  HalfCheetahMoreSensor:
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
      mode: transfer
      transfer_from: HalfCheetah-source
      regularizer_weight: 1.0
      latent_size: 256
      policy_head_layers: 2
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
