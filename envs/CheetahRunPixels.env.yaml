# Vec-to-pixel target task: dm_control cheetah-run seen through 84x84 colour frames of
# its tracking camera, the last 3 stacked along channels (pytorch_sac_ae's frame stack), actions
# repeated 4 times as in the source task CheetahRun. Shadows and reflections are off.
#
# Env spec of the launcher CheetahRunPixels beside this file. Keys of kind gymnasium: kind, id,
# kwargs, wrappers, copies; see mlagents_modelreg/launchers/spec.py. Behaviour name:
# 'CheetahRunPixels'.
# What the trainer sees: `python -m mlagents_modelreg.launchers.describe CheetahRunPixels`.
kind: gymnasium
id: dm_control/cheetah-run-v0
kwargs: {action_repeat: 4, width: 84, height: 84, camera_id: 0}
wrappers:
- vec_to_pixel
- name: stack_frames
  kwargs: {num_stack: 3}
copies: 1
