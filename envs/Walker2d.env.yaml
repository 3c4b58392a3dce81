# More-sensor source task: gymnasium's Walker2d-v5 as it is (paper, section 6).
#
# Env spec of the launcher Walker2d beside this file. Keys of kind gymnasium: kind, id, kwargs,
# wrappers, copies; see mlagents_modelreg/launchers/spec.py. Behaviour name: 'Walker2d'.
# What the trainer sees: `python -m mlagents_modelreg.launchers.describe Walker2d`.
kind: gymnasium
id: Walker2d-v5
kwargs: {}
wrappers: []
copies: 1
