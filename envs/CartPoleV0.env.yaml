# Vec-to-pixel source task as the authors ran it: gymnasium's CartPole-v0 from its state
# (episodes end after 200 steps, the authors' CartPole-v0; envs/CartPole is the 500-step v1).
#
# Env spec of the launcher CartPoleV0 beside this file. Behaviour name: 'CartPoleV0'
# (a PettingZoo env whose agents form several groups: one name per group).
# Keys: kind (gymnasium | pettingzoo), id, kwargs, wrappers, copies, and for pettingzoo
# behaviors and teams; see mlagents_modelreg/envs/gym_factory.py and
# mlagents_modelreg/envs/pettingzoo_groups.py.
# `python -m mlagents_modelreg.envs.describe` prints the shapes the trainer sees.
kind: gymnasium
id: CartPole-v0
kwargs: {}
wrappers: []
copies: 1
