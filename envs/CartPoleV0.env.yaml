# Vec-to-pixel source task as the authors ran it: gymnasium's CartPole-v0 from its state
# (episodes end after 200 steps, the authors' CartPole-v0; envs/CartPole is the 500-step v1).
#
# Env spec of the launcher CartPoleV0 beside this file. Keys of kind gymnasium: kind, id, kwargs,
# wrappers, copies; see mlagents_modelreg/launchers/spec.py. Behaviour name: 'CartPoleV0'.
# What the trainer sees: `python -m mlagents_modelreg.launchers.describe CartPoleV0`.
kind: gymnasium
id: CartPole-v0
kwargs: {}
wrappers: []
copies: 1
