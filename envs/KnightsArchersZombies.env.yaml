# PettingZoo example with two behaviours: butterfly knights_archers_zombies, 2 archers and
# 2 knights against zombies. Archers and knights share their spaces (27 entities x 5 values,
# flattened to 135 observations; 6 discrete actions) but not their name prefix, so they are two
# behaviours, KnightsArchersZombies_archer and KnightsArchersZombies_knight; the agents of one
# behaviour in one copy are a team (group ids, which POCA reads; 'teams: {}' turns them off).
# An agent killed by a zombie is reported done and waits for its copy's next episode, which
# starts when all four are done. Needs pygame. Train with
# trainer_configs/KnightsArchersZombies.yaml (dqn_modelreg).
#
# Env spec of the launcher KnightsArchersZombies beside this file. Behaviour name: 'KnightsArchersZombies'
# (a PettingZoo env whose agents form several groups: one name per group).
# Keys: kind (gymnasium | pettingzoo), id, kwargs, wrappers, copies, and for pettingzoo
# behaviors and teams; see mlagents_modelreg/envs/gym_factory.py and
# mlagents_modelreg/envs/pettingzoo_groups.py.
# `python -m mlagents_modelreg.envs.describe` prints the shapes the trainer sees.
kind: pettingzoo
id: pettingzoo.butterfly.knights_archers_zombies_v11
kwargs: {}
wrappers: []
copies: 1
