# Vec-to-pixel source task: gymnasium's Acrobot-v1 from its state.
#
# Env spec of the launcher Acrobot beside this file. Keys of kind gymnasium: kind, id, kwargs,
# wrappers, copies; see mlagents_modelreg/launchers/spec.py. Behaviour name: 'Acrobot'.
# What the trainer sees: `python -m mlagents_modelreg.launchers.describe Acrobot`.
kind: gymnasium
id: Acrobot-v1
kwargs: {}
wrappers: []
copies: 1
