# More-sensor source task: gymnasium's Hopper-v5 as it is (paper, section 6).
#
# Env spec of the launcher Hopper beside this file. Keys of kind gymnasium: kind, id, kwargs,
# wrappers, copies; see mlagents_modelreg/launchers/spec.py. Behaviour name: 'Hopper'.
# What the trainer sees: `python -m mlagents_modelreg.launchers.describe Hopper`.
kind: gymnasium
id: Hopper-v5
kwargs: {}
wrappers: []
copies: 1
