# Vec-to-pixel target task (paper's appendix): the Acrobot screen down-sampled to 40x40,
# current frame minus the previous one. gymnasium renders 500x500 (the paper's gym: 150x150).
# Rendering needs pygame.
#
# Env spec of the launcher AcrobotPixels beside this file. Keys of kind gymnasium: kind, id, kwargs,
# wrappers, copies; see mlagents_modelreg/launchers/spec.py. Behaviour name: 'AcrobotPixels'.
# What the trainer sees: `python -m mlagents_modelreg.launchers.describe AcrobotPixels`.
kind: gymnasium
id: Acrobot-v1
kwargs: {}
wrappers:
- name: vec_to_pixel
  kwargs:
    resize: [40, 40]
    difference: true
copies: 1
