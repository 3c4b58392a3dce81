# PettingZoo example: SISL pursuit, 8 pursuers as 8 agents of one behaviour (they share
# a 7x7x3 observation and 5 discrete actions). The 7x7 view is smaller than ML-Agents'
# simple/nature_cnn/resnet encoders accept: use network_settings.vis_encode_type match3 or
# fully_connected. Needs pygame (imported by pettingzoo.sisl).
# teams: {} sends no group ids: with them (drop the key: the 8 pursuers of a copy are one team,
# for POCA) ML-Agents stores the 7 teammates' observations with every experience, which SAC and
# DQN do not use.
#
# Env spec of the launcher Pursuit beside this file. Keys of kind pettingzoo: kind, id, kwargs,
# copies, behaviors, teams; see mlagents_modelreg/launchers/spec.py and
# mlagents_modelreg/launchers/pettingzoo_groups.py. Behaviour name: 'Pursuit', or one per group of
# agents.
# What the trainer sees: `python -m mlagents_modelreg.launchers.describe Pursuit`.
kind: pettingzoo
id: pettingzoo.sisl.pursuit_v5
kwargs: {}
copies: 1
teams: {}
