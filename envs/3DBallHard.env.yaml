# Broken-sensor target task: a MuJoCo stand-in for Unity ML-Agents' 3DBallHard example
# (mlagents_modelreg/envs/ball3d.py): 3DBall without the ball's velocity, observing the ball's
# position relative to the cube (27) and the cube's rotation (18) of the last 9 decisions, as
# two observations; 12 agent areas per build, 2 continuous actions.
#
# Env spec of the launcher 3DBallHard beside this file. Keys of kind factory: kind, factory, kwargs,
# areas_per_build; see mlagents_modelreg/launchers/spec.py. Behaviour name: '3DBallHard'.
# What the trainer sees: `python -m mlagents_modelreg.launchers.describe 3DBallHard`.
kind: factory
factory: mlagents_modelreg.envs.ball3d:make_ball3d
kwargs: {}
areas_per_build: 12
