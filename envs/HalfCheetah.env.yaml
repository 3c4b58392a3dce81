# More-sensor source task: gymnasium's HalfCheetah-v5 as it is (paper, section 6).
#
# Env spec of the launcher HalfCheetah beside this file (behaviour name 'HalfCheetah').
# Keys: kind (gymnasium | pettingzoo), id, kwargs, wrappers, copies; see
# mlagents_modelreg/envs/gym_factory.py. `python -m mlagents_modelreg.envs.describe`
# prints the shapes the trainer sees.
kind: gymnasium
id: HalfCheetah-v5
kwargs: {}
wrappers: []
copies: 1
