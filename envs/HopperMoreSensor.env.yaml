# More-sensor target task: Hopper-v5 with MuJoCo's cinert and cvel of every body
# (world body included) appended to the observation, as in the paper's appendix.
#
# Env spec of the launcher HopperMoreSensor beside this file (behaviour name 'HopperMoreSensor').
# Keys: kind (gymnasium | pettingzoo), id, kwargs, wrappers, copies; see
# mlagents_modelreg/envs/gym_factory.py. `python -m mlagents_modelreg.envs.describe`
# prints the shapes the trainer sees.
kind: gymnasium
id: Hopper-v5
kwargs: {}
wrappers: [more_sensor]
copies: 1
