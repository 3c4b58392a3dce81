# More-sensor source task: gymnasium's Walker2d-v5 as it is (paper, section 6).
#
# Env spec of the launcher Walker2d beside this file (behaviour name 'Walker2d').
# Keys: kind (gymnasium | pettingzoo), id, kwargs, wrappers, copies; see
# mlagents_modelreg/envs/gym_factory.py. `python -m mlagents_modelreg.envs.describe`
# prints the shapes the trainer sees.
kind: gymnasium
id: Walker2d-v5
kwargs: {}
wrappers: []
copies: 1
