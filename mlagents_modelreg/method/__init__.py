"""The method: the paper's math and what each mode does, apart from any trainer.

Belongs here: what one would port to another RL library to get the method. `regularizer` (the
latent dynamics model and its losses, pure torch), `modes` (what each mode loads, freezes, fits
and regularises: the table the docs render), `kickstart` (kickstarting's KL and schedule, pure
torch; beyond the paper) and `networks` (encoder -> L2-normalised latent -> head, the
architecture the regulariser acts on, built from ML-Agents' torch entities).

Imports: nothing else of this package but :mod:`mlagents_modelreg.paths` (besides it, torch
and ML-Agents' torch entities only). Every other layer may import it. Seam: `networks` sits
here, not in trainers, because the method defines the latent it regularises and the transfer
reuses its heads; the trainers, the export and the research tools all build on it. How the
method is wired into a trainer (YAML settings, checkpoints, buffers) is trainers' business: see
:mod:`mlagents_modelreg.trainers.settings` and :mod:`mlagents_modelreg.trainers.dynamics`.
"""
