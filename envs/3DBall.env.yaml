# Source task of the broken-sensor scenario: a MuJoCo stand-in for Unity ML-Agents' 3DBall
# example (mlagents_modelreg/envs/ball3d.py), rule for rule: 12 agent areas per build, decision
# period 5, 1000 decisions, mass and scale environment parameters. 8 observations (two
# components of the cube's rotation, the ball's position relative to the cube, its velocity),
# 2 continuous actions.
#
# Env spec of the launcher 3DBall beside this file. Keys of kind factory: kind, factory, kwargs,
# areas_per_build; see mlagents_modelreg/launchers/spec.py. Behaviour name: '3DBall'.
# What the trainer sees: `python -m mlagents_modelreg.launchers.describe 3DBall`.
kind: factory
factory: mlagents_modelreg.envs.ball3d:make_ball3d
kwargs: {}
areas_per_build: 12
