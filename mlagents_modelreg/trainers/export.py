"""ONNX export in the format Unity's inference engine reads.

ML-Agents 1.1.0's ModelSerializer calls `torch.onnx.export` with torch's defaults. Since torch
2.9 the default is the dynamo exporter, which needs onnxscript, writes opset 18 and puts the
weights in a separate `.data` file that ML-Agents never copies next to the final `.onnx`: the
exported policy is broken. This module replaces that one part behind ML-Agents' own interface
(ModelSerializer.export_policy_model, TorchModelSaver) and exports with the TorchScript-based
exporter at ML-Agents' opset 9, as ML-Agents intended.
"""

from __future__ import annotations

import glob
import os
from typing import Optional, Union

import torch
from mlagents.trainers.model_saver.torch_model_saver import (
    DEFAULT_CHECKPOINT_NAME,
    TorchModelSaver,
)
from mlagents.trainers.optimizer.torch_optimizer import TorchOptimizer
from mlagents.trainers.policy.torch_policy import TorchPolicy
from mlagents.trainers.settings import SerializationSettings, TrainerSettings
from mlagents.trainers.torch_entities.model_serialization import (
    ModelSerializer,
    exporting_to_onnx,
)
from mlagents_envs.logging_util import get_logger

from mlagents_modelreg.method.networks import eval_mode
from mlagents_modelreg.trainers.atomic_write import replaced_atomically
from mlagents_modelreg.trainers.checkpoint import describe_actions
from mlagents_modelreg.trainers.resume import check_resume

logger = get_logger(__name__)


class LegacyOnnxSerializer(ModelSerializer):
    """ModelSerializer that always uses the opset-9 TorchScript exporter."""

    def export_policy_model(self, output_filepath: str) -> None:
        """Writes `<output_filepath>.onnx`, a single self-contained file, in eval mode.

        Args:
            output_filepath: Path without the `.onnx` suffix, as ML-Agents passes it.
        """
        onnx_output_path = f"{output_filepath}.onnx"
        # Eval mode: BatchNorm layers (pixel_encoder: paper) export their running statistics.
        # The forked random state: tracing samples the policy's actions, which would draw
        # from torch's generator and make the rest of the run depend on how often it saves.
        with exporting_to_onnx(), eval_mode(self.policy.actor), torch.random.fork_rng():
            torch.onnx.export(
                self.policy.actor,
                self.dummy_input,
                onnx_output_path,
                opset_version=SerializationSettings.onnx_opset,
                input_names=self.input_names,
                output_names=self.output_names,
                dynamic_axes=self.dynamic_axes,
                dynamo=False,
            )
        logger.info(f"Exported {onnx_output_path}")


def describe_run(trainer_settings: TrainerSettings, policy: Optional[TorchPolicy]) -> str:
    """The settings a resumed checkpoint must match, in words, for error messages."""
    hyperparameters = trainer_settings.hyperparameters
    parts = [
        f"{key} {getattr(hyperparameters, key)}"
        for key in ("latent_size", "policy_head_layers")
        if hasattr(hyperparameters, key)
    ]
    if policy is not None:
        spec = policy.behavior_spec
        parts.append(f"observations {[tuple(obs.shape) for obs in spec.observation_specs]}")
        action_spec = spec.action_spec
        branches = action_spec.discrete_branches
        parts.append(
            describe_actions(action_spec.continuous_size, branches[0] if branches else 0)
            if len(branches) <= 1
            else f"discrete branches {branches}"
        )
    return ", ".join(parts)


class ModelRegModelSaver(TorchModelSaver):
    """TorchModelSaver whose exporter is LegacyOnnxSerializer, whose resume is strict and
    whose checkpoints a kill cannot truncate.

    ML-Agents loads a resumed checkpoint module by module and re-initialises what does not
    fit; this saver first checks that every registered module fits the file
    (mlagents_modelreg.trainers.resume) and stops the run otherwise.
    """

    exporter: Optional[ModelSerializer]

    def __init__(self, trainer_settings: TrainerSettings, model_path: str, load: bool = False):
        super().__init__(trainer_settings, model_path, load)
        self.trainer_settings = trainer_settings

    def register(self, module: Union[TorchPolicy, TorchOptimizer]) -> None:
        """Registers a policy or optimizer for checkpoints, as TorchModelSaver does."""
        had_exporter = self.exporter is not None
        super().register(module)
        if not had_exporter and self.exporter is not None:
            self.exporter = LegacyOnnxSerializer(self.policy)

    def save_checkpoint(self, behavior_name: str, step: int) -> tuple[str, list[str]]:
        """TorchModelSaver.save_checkpoint with each `.pt` file written whole or not at all.

        ML-Agents `torch.save`s in place; a run killed during the write of `checkpoint.pt`,
        the file `--resume` reads, could not be resumed at all.

        Returns:
            The step's `.onnx` path and, as auxiliary file, its `.pt` path (as ML-Agents).
        """
        os.makedirs(self.model_path, exist_ok=True)
        # A step file's partial copy left by a kill is never written over (its name has the
        # step); checkpoint.pt's is, by the next save.
        for stale in glob.glob(os.path.join(self.model_path, f"{behavior_name}-*.pt.partial")):
            os.remove(stale)
        checkpoint_path = os.path.join(self.model_path, f"{behavior_name}-{step}")
        state_dict = {name: module.state_dict() for name, module in self.modules.items()}
        step_checkpoint = f"{checkpoint_path}.pt"
        for path in (step_checkpoint, os.path.join(self.model_path, DEFAULT_CHECKPOINT_NAME)):
            with replaced_atomically(path) as file:
                torch.save(state_dict, file)
        self.export(checkpoint_path, behavior_name)
        return f"{checkpoint_path}.onnx", [step_checkpoint]

    def initialize_or_load(self, policy: Optional[TorchPolicy] = None) -> None:
        """As TorchModelSaver, after checking a resumed checkpoint fits every module.

        Raises:
            ResumeCheckpointError: If the run's checkpoint is missing, unsafe, truncated or
                does not fit (nothing is loaded then).
        """
        if self.load and self.initialize_path is None and policy is None:
            check_resume(
                os.path.join(self.model_path, DEFAULT_CHECKPOINT_NAME),
                self.modules,
                behavior_name=os.path.basename(os.path.normpath(self.model_path)),
                this_run=describe_run(self.trainer_settings, self.policy),
            )
        super().initialize_or_load(policy)


def export_stock_policies_with_legacy_exporter() -> None:
    """Makes ML-Agents' own ModelSerializer export as LegacyOnnxSerializer does.

    Stock trainers (ppo, sac, poca) build their saver with ML-Agents' ModelSerializer, whose
    `torch.onnx.export` call on torch >= 2.9 takes the dynamo exporter: the first checkpoint
    fails with "No module named 'onnxscript'" (or writes an .onnx whose weights are in a
    .data file ML-Agents does not copy). Called when the plugin loads, this replaces that one
    method, behind ML-Agents' own interface, so that every behaviour of a run, on a stock
    trainer or ours, exports ML-Agents' opset-9 file.
    """
    ModelSerializer.export_policy_model = LegacyOnnxSerializer.export_policy_model  # type: ignore[method-assign]
