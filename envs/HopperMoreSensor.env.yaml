# More-sensor target task: Hopper-v5 with MuJoCo's cinert and cvel of every body
# (world body included) appended to the observation, as in the paper's appendix.
#
# Env spec of the launcher HopperMoreSensor beside this file. Keys of kind gymnasium: kind, id,
# kwargs, wrappers, copies; see mlagents_modelreg/launchers/spec.py. Behaviour name:
# 'HopperMoreSensor'.
# What the trainer sees: `python -m mlagents_modelreg.launchers.describe HopperMoreSensor`.
kind: gymnasium
id: Hopper-v5
kwargs: {}
wrappers: [more_sensor]
copies: 1
