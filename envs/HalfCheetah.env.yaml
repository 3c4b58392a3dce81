# More-sensor source task: gymnasium's HalfCheetah-v5 as it is (paper, section 6).
#
# Env spec of the launcher HalfCheetah beside this file. Keys of kind gymnasium: kind, id, kwargs,
# wrappers, copies; see mlagents_modelreg/launchers/spec.py. Behaviour name: 'HalfCheetah'.
# What the trainer sees: `python -m mlagents_modelreg.launchers.describe HalfCheetah`.
kind: gymnasium
id: HalfCheetah-v5
kwargs: {}
wrappers: []
copies: 1
