# Variant of envs/3DBallHard for studying the stand-in's difficulty: a contact four times
# stiffer than the shipped one (MuJoCo time constant 0.01 s on 4 MuJoCo steps per Unity physics
# step, against 0.04 s on one), nearer PhysX's rigid contact; the platform still turns once per
# Unity step (docs/results/3dball/unity-comparison.md, "Contact model"). Use it in a grid with
# target_launcher: variants/stiff/3DBallHard.
#
# Env spec of the launcher 3DBallHard beside this file. Keys of kind factory: kind, factory, kwargs,
# areas_per_build; see mlagents_modelreg/launchers/spec.py. Behaviour name: '3DBallHard'.
# What the trainer sees: `python -m mlagents_modelreg.launchers.describe 3DBallHard`.
kind: factory
factory: mlagents_modelreg.envs.ball3d:make_ball3d
kwargs: {physics_substeps: 4, contact_time_constant: 0.01}
areas_per_build: 12
