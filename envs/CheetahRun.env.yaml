# Vec-to-pixel source task: dm_control cheetah-run from its state (17 floats).
# Actions repeat 4 times, as pytorch_sac_ae (the SAC the paper follows here) does for cheetah;
# source and target must repeat alike for the dynamics model to transfer.
#
# Env spec of the launcher CheetahRun beside this file (behaviour name 'CheetahRun').
# Keys: kind (gymnasium | pettingzoo), id, kwargs, wrappers, copies; see
# mlagents_modelreg/envs/gym_factory.py. `python -m mlagents_modelreg.envs.describe`
# prints the shapes the trainer sees.
kind: gymnasium
id: dm_control/cheetah-run-v0
kwargs: {action_repeat: 4}
wrappers: []
copies: 1
