# Vec-to-pixel source task: dm_control cheetah-run from its state (17 floats).
# Actions repeat 4 times, as pytorch_sac_ae (the SAC the paper follows here) does for cheetah;
# source and target must repeat alike for the dynamics model to transfer.
#
# Env spec of the launcher CheetahRun beside this file. Keys of kind gymnasium: kind, id, kwargs,
# wrappers, copies; see mlagents_modelreg/launchers/spec.py. Behaviour name: 'CheetahRun'.
# What the trainer sees: `python -m mlagents_modelreg.launchers.describe CheetahRun`.
kind: gymnasium
id: dm_control/cheetah-run-v0
kwargs: {action_repeat: 4}
wrappers: []
copies: 1
