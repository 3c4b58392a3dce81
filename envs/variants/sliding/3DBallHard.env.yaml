# Variant of envs/3DBallHard for studying the stand-in's difficulty: no friction between ball and
# cube, so the ball slides (accelerating at g sin(theta), 1.4 times a rolling ball) as it would
# on a slippery material in Unity (the ball's own material in Unity's prefab is not published;
# docs/results/3dball/unity-comparison.md). Use it in a grid with target_launcher:
# variants/sliding/3DBallHard.
#
# Env spec of the launcher 3DBallHard beside this file. Keys of kind factory: kind, factory, kwargs,
# areas_per_build; see mlagents_modelreg/launchers/spec.py. Behaviour name: '3DBallHard'.
# What the trainer sees: `python -m mlagents_modelreg.launchers.describe 3DBallHard`.
kind: factory
factory: mlagents_modelreg.envs.ball3d:make_ball3d
kwargs: {friction: 0.0}
areas_per_build: 12
