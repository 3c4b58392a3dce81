# PettingZoo example with two behaviours: butterfly knights_archers_zombies, 2 archers and
# 2 knights against zombies. Archers and knights share their spaces (27 entities x 5 values,
# flattened to 135 observations; 6 discrete actions) but not their name prefix, so they are two
# behaviours, KnightsArchersZombies_archer and KnightsArchersZombies_knight; the agents of one
# behaviour in one copy are a team (group ids, which POCA reads; 'teams: {}' turns them off).
# An agent killed by a zombie is reported done and waits for its copy's next episode, which
# starts when all four are done. Needs pygame. Train with
# trainer_configs/KnightsArchersZombies.yaml (dqn_modelreg).
#
# Env spec of the launcher KnightsArchersZombies beside this file. Keys of kind pettingzoo: kind,
# id, kwargs, copies, behaviors, teams; see mlagents_modelreg/launchers/spec.py and
# mlagents_modelreg/launchers/pettingzoo_groups.py. Behaviour name: 'KnightsArchersZombies', or one
# per group of agents.
# What the trainer sees: `python -m mlagents_modelreg.launchers.describe KnightsArchersZombies`.
kind: pettingzoo
id: pettingzoo.butterfly.knights_archers_zombies_v11
kwargs: {}
copies: 1
