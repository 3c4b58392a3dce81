# Variant of envs/CartPolePixelsV0 for studying the preprocessing: the crop resized with
# bicubic interpolation (PIL's antialiased BICUBIC, what the authors' CartPole code and the
# PyTorch DQN tutorial do with torchvision's T.Resize) instead of area averaging. Use it in a
# grid with target_launcher: variants/bicubic/CartPolePixelsV0.
#
# Env spec of the launcher CartPolePixelsV0 beside this file. Keys of kind gymnasium: kind, id,
# kwargs, wrappers, copies; see mlagents_modelreg/launchers/spec.py. Behaviour name:
# 'CartPolePixelsV0'.
# What the trainer sees: `python -m mlagents_modelreg.launchers.describe CartPolePixelsV0`.
kind: gymnasium
id: CartPole-v0
kwargs: {}
wrappers:
- name: vec_to_pixel
  kwargs:
    crop: [160, 0, 160, 360]
    center_on: cartpole
    resize: [40, 90]
    resample: bicubic
    difference: true
copies: 1
