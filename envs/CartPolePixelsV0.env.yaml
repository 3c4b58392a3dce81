# Vec-to-pixel target task as the authors ran it: CartPolePixels on gymnasium's CartPole-v0
# (episodes end after 200 steps; envs/CartPolePixels is the 500-step v1). The 400x600 screen
# cropped to rows 160-320 and a 360 pixel window centred on the cart, resized to 40x90, current
# frame minus the previous one (the PyTorch DQN tutorial's preprocessing). Needs pygame.
#
# Env spec of the launcher CartPolePixelsV0 beside this file. Behaviour name: 'CartPolePixelsV0'
# (a PettingZoo env whose agents form several groups: one name per group).
# Keys: kind (gymnasium | pettingzoo), id, kwargs, wrappers, copies, and for pettingzoo
# behaviors and teams; see mlagents_modelreg/envs/gym_factory.py and
# mlagents_modelreg/envs/pettingzoo_groups.py.
# `python -m mlagents_modelreg.envs.describe` prints the shapes the trainer sees.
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
