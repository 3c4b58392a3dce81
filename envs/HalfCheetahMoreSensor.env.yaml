# More-sensor target task: HalfCheetah-v5 with MuJoCo's cinert and cvel of every body
# (world body included) appended to the observation, as in the paper's appendix.
#
# Env spec of the launcher HalfCheetahMoreSensor beside this file. Keys of kind gymnasium: kind, id,
# kwargs, wrappers, copies; see mlagents_modelreg/launchers/spec.py. Behaviour name:
# 'HalfCheetahMoreSensor'.
# What the trainer sees: `python -m mlagents_modelreg.launchers.describe HalfCheetahMoreSensor`.
kind: gymnasium
id: HalfCheetah-v5
kwargs: {}
wrappers: [more_sensor]
copies: 1
