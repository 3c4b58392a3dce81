"""The trainers that plug into mlagents-learn, and what they read and write.

Belongs here: `sac/` and `dqn/` (trainer and optimizer each), `settings` (the YAML
hyperparameters, validated), `dynamics` (the method's model set up per mode from a source
checkpoint and fitted on replay batches), `time_aligned` (the time-aligned baseline's data file
and pre-training), `trainer_mixin` (what both trainers share), `replay`, `replay_storage`,
`multistep`, `system_memory` (replay memory), `checkpoint` (reading a source), `resume`,
`export` (ONNX), `episode_log` (episodes.csv), `counts`, `atomic_write` and `torch_threads`
(torch's thread count in a trainer process).

Imports: :mod:`mlagents_modelreg.method` and :mod:`mlagents_modelreg.paths`; never the runtime
patches, the research tools, the environment side or the entry points. It may be imported by
:mod:`mlagents_modelreg.runtime`, :mod:`mlagents_modelreg.research` and the entry points.
Seams: `settings` and `dynamics` sit here, not in method, because they tie the method to
ML-Agents' trainer config, checkpoints and buffers; `torch_threads` sits here because the
trainers apply it when they are built and the settings check it, and no runtime patch uses it.
"""
