# Vec-to-pixel source task: gymnasium's CartPole-v1 from its state.
#
# Env spec of the launcher CartPole beside this file. Keys of kind gymnasium: kind, id, kwargs,
# wrappers, copies; see mlagents_modelreg/launchers/spec.py. Behaviour name: 'CartPole'.
# What the trainer sees: `python -m mlagents_modelreg.launchers.describe CartPole`.
kind: gymnasium
id: CartPole-v1
kwargs: {}
wrappers: []
copies: 1
