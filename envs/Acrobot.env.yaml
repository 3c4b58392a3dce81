# Vec-to-pixel source task: gymnasium's Acrobot-v1 from its state.
#
# Env spec of the launcher Acrobot beside this file (behaviour name 'Acrobot').
# Keys: kind (gymnasium | pettingzoo), id, kwargs, wrappers, copies; see
# mlagents_modelreg/envs/gym_factory.py. `python -m mlagents_modelreg.envs.describe`
# prints the shapes the trainer sees.
kind: gymnasium
id: Acrobot-v1
kwargs: {}
wrappers: []
copies: 1
