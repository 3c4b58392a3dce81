"""Entry point of the `mlagents.trainer_type` plugin group."""

from __future__ import annotations

import os
import sys
from typing import Any


def get_trainer_types() -> tuple[dict[str, Any], dict[str, Any]]:
    """Registers the trainer types of this package with mlagents-learn.

    Also records this interpreter in MLAGENTS_MODELREG_PYTHON, so that the environment
    launchers in envs/, which mlagents-learn starts as child processes, run on the same
    Python and packages; and, since mlagents-learn loads plugins before it creates any
    environment, adjusts ML-Agents for the whole run:
    - stock trainers export ONNX with ML-Agents' opset-9 exporter
      (mlagents_modelreg.trainers.export);
    - SIGTERM saves as Ctrl-C does, workers die with the trainer, and a trainer started by
      `mlagents-modelreg experiment` dies with it (mlagents_modelreg.runtime.signals);
    - the run folder is inside --results-dir and trained by this process alone
      (mlagents_modelreg.runtime.run_guard), and ML-Agents' writes there follow no planted link
      (mlagents_modelreg.runtime.results_writes);
    - the trainer's gRPC port listens on localhost only and parses observations fast
      (mlagents_modelreg.runtime.grpc_bind);
    - the trainer blocks instead of spinning while it waits for its environment workers
      (mlagents_modelreg.runtime.env_manager);
    - config and checkpoint errors end with their message, no traceback
      (mlagents_modelreg.runtime.error_report);
    - the heap's free pages go back to the kernel every few seconds
      (mlagents_modelreg.runtime.allocator).

    Returns:
        ({trainer name: trainer class}, {trainer name: settings class}).
    """
    from mlagents_modelreg.runtime import allocator, env_manager, error_report, grpc_bind, signals
    from mlagents_modelreg.trainers.dqn.trainer import TRAINER_NAME as DQN_NAME
    from mlagents_modelreg.trainers.dqn.trainer import DQNModelRegTrainer
    from mlagents_modelreg.trainers.export import export_stock_policies_with_legacy_exporter
    from mlagents_modelreg.trainers.sac.trainer import TRAINER_NAME as SAC_NAME
    from mlagents_modelreg.trainers.sac.trainer import SACModelRegTrainer
    from mlagents_modelreg.trainers.settings import DQNModelRegSettings, SACModelRegSettings

    export_stock_policies_with_legacy_exporter()
    signals.install()
    if signals.is_mlagents_learn(sys.argv[0]):  # not a program that merely loads the plugins
        from mlagents_modelreg.runtime import results_writes, run_guard

        run_guard.install()
        results_writes.install()
    grpc_bind.install()
    env_manager.install()
    allocator.start_releasing_free_memory()
    error_report.install()

    os.environ.setdefault("MLAGENTS_MODELREG_PYTHON", sys.executable)
    trainers = {SAC_NAME: SACModelRegTrainer, DQN_NAME: DQNModelRegTrainer}
    settings = {SAC_NAME: SACModelRegSettings, DQN_NAME: DQNModelRegSettings}
    return trainers, settings
