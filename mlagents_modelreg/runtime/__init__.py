"""What the plugin changes in mlagents-learn, for every trainer in the process.

Belongs here: the process patches that :func:`mlagents_modelreg.plugin.get_trainer_types`
installs when mlagents-learn loads the plugin (`signals`, `run_guard`, `results_writes`,
`grpc_bind` with `message_parsing`, `env_manager`, `error_report`, `allocator`), the checks
they make (`torch_device`, `folder_lock`) and `children` (mlagents-learn processes that die and
stop with the grid that started them, which `signals` honours on the trainer's end). None of
them knows a trainer type: they act on stock sac and ppo as well.

Imports: :mod:`mlagents_modelreg.trainers` (its file helpers), :mod:`mlagents_modelreg.method`,
:mod:`mlagents_modelreg.host` (the wire format the build speaks) and
:mod:`mlagents_modelreg.paths`; never a research tool or an entry point. It may be imported by
:mod:`mlagents_modelreg.research` and the entry points. Seam: the plugin entry point itself,
which registers the trainers and installs these patches, is the root module
:mod:`mlagents_modelreg.plugin`, above both, so that pyproject.toml's entry point keeps its name.
"""
