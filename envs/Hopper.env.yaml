# More-sensor source task: gymnasium's Hopper-v5 as it is (paper, section 6).
#
# Env spec of the launcher Hopper beside this file (behaviour name 'Hopper').
# Keys: kind (gymnasium | pettingzoo), id, kwargs, wrappers, copies; see
# mlagents_modelreg/envs/gym_factory.py. `python -m mlagents_modelreg.envs.describe`
# prints the shapes the trainer sees.
kind: gymnasium
id: Hopper-v5
kwargs: {}
wrappers: []
copies: 1
