# PettingZoo example: SISL pursuit, 8 pursuers as 8 agents of one behaviour (they share
# a 7x7x3 observation and 5 discrete actions). The 7x7 view is smaller than ML-Agents'
# simple/nature_cnn/resnet encoders accept: use network_settings.vis_encode_type match3 or
# fully_connected. Needs pygame (imported by pettingzoo.sisl).
#
# Env spec of the launcher Pursuit beside this file (behaviour name 'Pursuit').
# Keys: kind (gymnasium | pettingzoo), id, kwargs, wrappers, copies; see
# mlagents_modelreg/envs/gym_factory.py. `python -m mlagents_modelreg.envs.describe`
# prints the shapes the trainer sees.
kind: pettingzoo
id: pettingzoo.sisl.pursuit_v5
kwargs: {}
wrappers: []
copies: 1
