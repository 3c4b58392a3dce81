"""ML-Agents' own writes into a run folder, made never to follow a link planted there.

ML-Agents writes the final `<behaviour>.onnx` copy (TorchModelSaver.copy_final_model, with
shutil.copyfile), `run_logs/timers.json` and `configuration.yaml` (learn.write_timing_tree,
learn.write_run_options) and `run_logs/training_status.json` (GlobalTrainingStatus.save_state)
with a plain `open(path, "w")`: a link planted at one of those paths (a shared results
folder; `--force` over a folder someone else prepared) has the file it points to written
over, anywhere the user can write. Each is replaced here behind ML-Agents' own interface (the
same names, arguments and file contents) by a write through
mlagents_modelreg.trainers.atomic_write.replaced_atomically, which replaces a link at the path with
a file and leaves its target alone (and leaves no half-written file after a kill).
"""

from __future__ import annotations

import json
import os
from typing import Any

import yaml
from mlagents.trainers.model_saver.torch_model_saver import TorchModelSaver
from mlagents.trainers.settings import SerializationSettings
from mlagents.trainers.training_status import GlobalTrainingStatus, StatusMetaData, StatusType
from mlagents_envs.logging_util import get_logger
from mlagents_envs.timers import get_timer_tree

from mlagents_modelreg.runtime.run_guard import learn_modules
from mlagents_modelreg.trainers.atomic_write import replaced_atomically

logger = get_logger(__name__)


def write_text(path: str, text: str) -> None:
    """Writes `path` whole, replacing (never following) a link there."""
    with replaced_atomically(path) as file:
        file.write(text.encode("utf-8"))


def copy_final_model(self: TorchModelSaver, source_nn_path: str) -> None:
    """TorchModelSaver.copy_final_model of ML-Agents 1.1.0, not following a link at the copy."""
    final_model_name = os.path.splitext(source_nn_path)[0]
    if SerializationSettings.convert_to_onnx:
        source_path = f"{final_model_name}.onnx"
        destination_path = f"{self.model_path}.onnx"
        try:
            with open(source_path, "rb") as source:
                data = source.read()
            with replaced_atomically(destination_path) as destination:
                destination.write(data)
            logger.info(f"Copied {source_path} to {destination_path}.")
        except OSError:  # as ML-Agents: a missing export is not an error here
            pass


def save_state(path: str) -> None:
    """GlobalTrainingStatus.save_state of ML-Agents 1.1.0, not following a link at `path`."""
    GlobalTrainingStatus.saved_state[StatusType.STATS_METADATA.value] = StatusMetaData().to_dict()
    write_text(path, json.dumps(GlobalTrainingStatus.saved_state, indent=4))


def write_timing_tree(output_dir: str) -> None:
    """learn.write_timing_tree of ML-Agents 1.1.0, not following a link at timers.json."""
    timing_path = os.path.join(output_dir, "timers.json")
    try:
        write_text(timing_path, json.dumps(get_timer_tree(), indent=4))
    except FileNotFoundError:
        logger.warning(f"Unable to save to {timing_path}. Make sure the directory exists")


def write_run_options(output_dir: str, run_options: Any) -> None:
    """learn.write_run_options of ML-Agents 1.1.0, not following a link at configuration.yaml."""
    run_options_path = os.path.join(output_dir, "configuration.yaml")
    try:
        write_text(run_options_path, yaml.dump(run_options.as_dict(), sort_keys=False))
    except FileNotFoundError:
        logger.warning(
            f"Unable to save configuration to {run_options_path}. Make sure the directory exists"
        )


_installed = False


def install() -> None:
    """Replaces the four writers where ML-Agents looks them up, once (in mlagents-learn)."""
    global _installed
    if _installed:
        return
    TorchModelSaver.copy_final_model = copy_final_model  # type: ignore[method-assign]
    GlobalTrainingStatus.save_state = staticmethod(save_state)  # type: ignore[method-assign]
    for module in learn_modules():
        module.write_timing_tree = write_timing_tree  # type: ignore[attr-defined]
        module.write_run_options = write_run_options  # type: ignore[attr-defined]
    _installed = True
