"""Checking a run's own checkpoint before `--resume` loads anything from it.

ML-Agents' TorchModelSaver loads a resumed checkpoint with `strict=False` and only warns
("Failed to load for module ... Initializing") when a module is missing or has another
shape; training then goes on from a half-initialised model and the next save writes over the
trained run. Here every module the run registered is checked against the file first (names,
tensor shapes, optimizer parameter groups), and any mismatch stops the run with one error
naming the file, the modules and both sets of settings, before anything is loaded or saved.
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping
from typing import Any

import torch
from mlagents.trainers.exception import TrainerConfigError
from mlagents_envs.logging_util import get_logger

from mlagents_modelreg.trainers.checkpoint import (
    DYNAMICS_MODULE,
    ENTROPY_COEFFICIENT_MODULE,
    EPISODE_COUNT_MODULE,
    LATENT_STATISTICS_MODULE,
    POLICY_MODULE,
    REWARD_SIGNAL_UPDATE_COUNT_MODULE,
    UPDATE_COUNT_MODULE,
    describe_actions,
    refusal_reason,
)

logger = get_logger(__name__)

#: Modules a resumed checkpoint may lack (written before they were added on 2026-12-18),
#: and what a run resumed without them does.
OPTIONAL_RESUME_MODULES: dict[str, str] = {
    ENTROPY_COEFFICIENT_MODULE: "the entropy coefficient starts again at init_entcoef, as "
    "in ML-Agents' own resume",
    UPDATE_COUNT_MODULE: "the updates made before are counted from the step, so updates cut "
    "short by the stop are not made up",
    EPISODE_COUNT_MODULE: "the episode count starts again at 0 (the first episode copies the "
    "target network)",
    REWARD_SIGNAL_UPDATE_COUNT_MODULE: "the reward-signal updates made before are counted "
    "from the step, so those cut short by the stop are not made up",
    LATENT_STATISTICS_MODULE: "the latent statistics (what targets with latent_moment_weight "
    "match) hold only the latents seen from now on",
}

#: How many mismatching tensors an error lists before it says "and N more".
_MAX_LISTED = 5
_HEAD_LAYER = re.compile(r"network_body\.policy_head\.seq_layers\.(\d+)\.weight$")


class ResumeCheckpointError(TrainerConfigError):
    """The checkpoint of the run being resumed cannot be loaded completely."""


def read_resume_checkpoint(path: str) -> dict[str, Any]:
    """Reads a run's `checkpoint.pt` as data (`weights_only=True`), never running code.

    Raises:
        ResumeCheckpointError: If the file is missing, truncated, unsafe or not a dict.
    """
    if not os.path.isfile(path):
        raise ResumeCheckpointError(
            f"--resume: expected the run's checkpoint {path!r}, got no such file; "
            "start a new run (another --run-id, or --force) instead of resuming"
        )
    try:
        saved = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as error:  # truncated zip, pickle with code, foreign format, ...
        raise ResumeCheckpointError(
            f"--resume: {path!r} cannot be read (truncated, foreign or unsafe); it was left "
            "as it was: restore it from a copy, or start a new run (another --run-id, or "
            f"--force). {refusal_reason(error)}"
        ) from error
    if not isinstance(saved, dict):
        raise ResumeCheckpointError(
            f"--resume: expected {path!r} to hold a dict of modules, got "
            f"{type(saved).__name__}; it was left as it was"
        )
    return saved


def _tensor_mismatches(name: str, saved: Any, module: torch.nn.Module) -> list[str]:
    if not isinstance(saved, Mapping):
        return [f"{name}: expected a state dict, got {type(saved).__name__}"]
    problems: list[str] = []
    current = module.state_dict()
    missing = [key for key in current if key not in saved]
    unexpected = [key for key in saved if key not in current]
    if missing:
        problems.append(f"{name}: missing {missing[:_MAX_LISTED]}")
    if unexpected:
        problems.append(f"{name}: not in this run {unexpected[:_MAX_LISTED]}")
    for key, value in current.items():
        stored = saved.get(key)
        if (
            isinstance(stored, torch.Tensor)
            and isinstance(value, torch.Tensor)
            and tuple(stored.shape) != tuple(value.shape)
        ):
            problems.append(
                f"{name}.{key}: checkpoint {tuple(stored.shape)}, this run {tuple(value.shape)}"
            )
    return problems


def _optimizer_mismatches(name: str, saved: Any, optimizer: torch.optim.Optimizer) -> list[str]:
    if not isinstance(saved, Mapping) or "param_groups" not in saved:
        return [f"{name}: expected an optimizer state dict, got {type(saved).__name__}"]
    groups = saved["param_groups"]
    sizes = [len(group["params"]) for group in groups]
    expected = [len(group["params"]) for group in optimizer.param_groups]
    if sizes != expected:
        return [f"{name}: checkpoint has parameter groups of {sizes}, this run {expected}"]
    parameters = [p for group in optimizer.param_groups for p in group["params"]]
    indices = [index for group in groups for index in group["params"]]
    problems = []
    for index, parameter in zip(indices, parameters, strict=True):
        state = saved.get("state", {}).get(index, {})
        average = state.get("exp_avg") if isinstance(state, Mapping) else None
        if isinstance(average, torch.Tensor) and average.shape != parameter.shape:
            problems.append(
                f"{name}[{index}]: checkpoint {tuple(average.shape)}, "
                f"this run {tuple(parameter.shape)}"
            )
    return problems


def module_mismatches(saved: Mapping[str, Any], modules: Mapping[str, Any]) -> list[str]:
    """Every way in which `saved` cannot be loaded into `modules` completely.

    Args:
        saved: The checkpoint (module name -> state dict).
        modules: What the run registered with its saver (module name -> module).

    Returns:
        One line per problem; empty when every module loads with every tensor.
    """
    missing = [
        name for name in modules if name not in saved and name not in OPTIONAL_RESUME_MODULES
    ]
    problems = [f"missing modules {missing}"] if missing else []
    for name, module in modules.items():
        if name not in saved:
            continue
        if isinstance(module, torch.nn.Module):
            problems += _tensor_mismatches(name, saved[name], module)
        elif isinstance(module, torch.optim.Optimizer):
            problems += _optimizer_mismatches(name, saved[name], module)
    return problems


def describe_saved_settings(saved: Mapping[str, Any]) -> str:
    """What a model-regularised checkpoint says about its settings, as far as it can tell."""
    parts = []
    dynamics = saved.get(DYNAMICS_MODULE)
    if isinstance(dynamics, Mapping) and isinstance(
        dynamics.get("transition.weight"), torch.Tensor
    ):
        transition = dynamics["transition.weight"].shape
        if isinstance(dynamics.get("action_encoder.weight"), torch.Tensor):
            continuous = dynamics["action_encoder.weight"].shape[1]
            parts += [f"latent_size {transition[0]}", describe_actions(continuous, 0)]
        else:
            parts += [f"latent_size {transition[1]}", describe_actions(0, transition[0])]
    policy = saved.get(POLICY_MODULE)
    if isinstance(policy, Mapping):
        layers = {m.group(1) for key in policy if (m := _HEAD_LAYER.search(str(key)))}
        parts.append(f"policy_head_layers {len(layers)}")
    return ", ".join(parts) if parts else "settings it does not record"


def check_resume(
    path: str, modules: Mapping[str, Any], *, behavior_name: str, this_run: str
) -> None:
    """Stops a resume whose checkpoint does not fit every module of this run.

    Args:
        path: The run's `checkpoint.pt`.
        modules: What the run registered with its saver.
        behavior_name: The behaviour, for the message.
        this_run: The settings of this run in words (latent size, head, specs).

    Raises:
        ResumeCheckpointError: Naming the file, what does not fit and both sets of settings.
    """
    saved = read_resume_checkpoint(path)
    problems = module_mismatches(saved, modules)
    if not problems:
        for name, consequence in OPTIONAL_RESUME_MODULES.items():
            if name in modules and name not in saved:
                logger.warning(f"{behavior_name}: {path} has no {name!r}: {consequence}")
        return
    listed = "; ".join(problems[:_MAX_LISTED])
    if len(problems) > _MAX_LISTED:
        listed += f"; and {len(problems) - _MAX_LISTED} more"
    raise ResumeCheckpointError(
        f"--resume of behaviour {behavior_name!r}: checkpoint {path!r} does not fit this run "
        f"({listed}). The checkpoint was written with {describe_saved_settings(saved)}; this "
        f"run is configured with {this_run}. Expected the settings the run was trained with: "
        "resume with those, or start a new run (another --run-id). Nothing was loaded or "
        "saved; the run's files are as they were."
    )
