# Vec-to-pixel target task as the authors ran it: CartPolePixels on gymnasium's CartPole-v0
# (episodes end after 200 steps; envs/CartPolePixels is the 500-step v1). The 400x600 screen
# cropped to rows 160-320 and a 360 pixel window centred on the cart, resized to 40x90, current
# frame minus the previous one (the PyTorch DQN tutorial's preprocessing). Needs pygame.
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
    difference: true
copies: 1
