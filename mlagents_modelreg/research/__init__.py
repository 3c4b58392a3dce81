"""The research tools behind `mlagents-modelreg`, and the demo.

Belongs here: what runs outside mlagents-learn to plan, launch, read and judge runs. `runs`
(launching mlagents-learn), `experiment`, `scenarios`, `ray_runs`, `grid_status`, `kept_runs`,
`run_folder` (grids of runs), `report`, `curves`, `seed_stats` (comparing them over seeds),
`inspect_source`, `jump_start`, `rollouts`, `evaluate`, `alignment_rollouts` (reading a
trained source or an exported policy), and `demo` (`make demo`).

Imports: any layer below (:mod:`mlagents_modelreg.runtime`, :mod:`mlagents_modelreg.trainers`,
:mod:`mlagents_modelreg.method`, :mod:`mlagents_modelreg.launchers` and the environment side,
:mod:`mlagents_modelreg.paths`); not the entry points. Only :mod:`mlagents_modelreg.cli` and the
tests import it: nothing that mlagents-learn loads does.
"""
