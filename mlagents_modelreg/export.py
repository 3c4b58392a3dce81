"""ONNX export in the format Unity's inference engine reads.

ML-Agents 1.1.0's ModelSerializer calls `torch.onnx.export` with torch's defaults. Since torch
2.9 the default is the dynamo exporter, which needs onnxscript, writes opset 18 and puts the
weights in a separate `.data` file that ML-Agents never copies next to the final `.onnx`: the
exported policy is broken. This module replaces that one part behind ML-Agents' own interface
(ModelSerializer.export_policy_model, TorchModelSaver) and exports with the TorchScript-based
exporter at ML-Agents' opset 9, as ML-Agents intended.
"""

from __future__ import annotations

from typing import Union

import torch
from mlagents.trainers.model_saver.torch_model_saver import TorchModelSaver
from mlagents.trainers.optimizer.torch_optimizer import TorchOptimizer
from mlagents.trainers.policy.torch_policy import TorchPolicy
from mlagents.trainers.settings import SerializationSettings
from mlagents.trainers.torch_entities.model_serialization import (
    ModelSerializer,
    exporting_to_onnx,
)
from mlagents_envs.logging_util import get_logger

from mlagents_modelreg.networks import eval_mode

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
        with exporting_to_onnx(), eval_mode(self.policy.actor):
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


class ModelRegModelSaver(TorchModelSaver):
    """TorchModelSaver whose exporter is LegacyOnnxSerializer."""

    def register(self, module: Union[TorchPolicy, TorchOptimizer]) -> None:
        """Registers a policy or optimizer for checkpoints, as TorchModelSaver does."""
        had_exporter = self.exporter is not None
        super().register(module)
        if not had_exporter and self.exporter is not None:
            self.exporter = LegacyOnnxSerializer(self.policy)
