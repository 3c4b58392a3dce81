# Vec-to-pixel target task (paper's appendix): the 400x600 CartPole screen cropped to rows
# 160-320 and a 360 pixel window centred on the cart, resized to 40x90, current frame minus the
# previous one (the PyTorch DQN tutorial's preprocessing). Rendering needs pygame.
#
# Env spec of the launcher CartPolePixels beside this file. Keys of kind gymnasium: kind, id,
# kwargs, wrappers, copies; see mlagents_modelreg/launchers/spec.py. Behaviour name:
# 'CartPolePixels'.
# What the trainer sees: `python -m mlagents_modelreg.launchers.describe CartPolePixels`.
kind: gymnasium
id: CartPole-v1
kwargs: {}
wrappers:
- name: vec_to_pixel
  kwargs:
    crop: [160, 0, 160, 360]
    center_on: cartpole
    resize: [40, 90]
    difference: true
copies: 1
