"""How an update runs: ML-Agents' code as it is, or the fast path with the same math.

`update_backend: mlagents` keeps every operation of today's update (and so every number of
the results in docs/results). `update_backend: fast` computes the same losses in the same
order, and changes only how:
- the networks' linear layers run on the faster matrix-multiply kernel of the machine
  (`linear_kernel`, see linear_kernels.py), timed once per machine;
- ML-Agents' Swish (x * sigmoid(x), two kernels forward and three backward) is torch's SiLU,
  the same function in one kernel each way;
- Adam is torch's fused implementation (one kernel per parameter group, not one loop of
  small ops per tensor);
- target networks are soft-updated with torch's multi-tensor ops;
- and the trainers skip work whose result ML-Agents throws away (SAC: Q1's weight gradients
  from the policy loss; see sac/fast_update.py).
Results differ from the `mlagents` path by floating-point rounding only
(tests/trainers/test_fast_update.py).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Protocol

import torch
from mlagents.trainers.torch_entities.layers import Swish
from mlagents_envs.logging_util import get_logger

from mlagents_modelreg.trainers.linear_kernels import fastest_linear_kernel, route_linear_layers

logger = get_logger(__name__)

#: The values of `update_backend`.
UPDATE_BACKENDS = ("mlagents", "fast")


def _silu(data: torch.Tensor) -> torch.Tensor:
    """Swish as one kernel; as ML-Agents writes it where a graph is traced or exported."""
    if torch.jit.is_tracing() or torch.onnx.is_in_onnx_export():
        return torch.mul(data, torch.sigmoid(data))
    return torch.nn.functional.silu(data)


class BackendSettings(Protocol):
    """The hyperparameters an UpdateBackend is made from (both trainers' settings have them)."""

    update_backend: str
    linear_kernel: str
    batch_size: int


class UpdateBackend:
    """What an optimizer does differently on the fast path; on `mlagents` nothing at all.

    Args:
        name: One of UPDATE_BACKENDS.
        linear_kernel: One of linear_kernels.LINEAR_KERNELS (fast path only).
        batch_size: The update's batch, for timing the kernels on its shape.
        width: The networks' hidden units, ditto.
    """

    def __init__(self, name: str, *, linear_kernel: str, batch_size: int, width: int) -> None:
        if name not in UPDATE_BACKENDS:
            raise ValueError(f"update_backend: expected one of {UPDATE_BACKENDS}, got {name!r}")
        self.fast = name == "fast"
        #: Parameter lists by module, listed once: walking a module tree at every update is
        #: a measurable part of a small network's update.
        self._parameter_lists: dict[int, list[torch.nn.Parameter]] = {}
        self.kernel = "torch"
        if self.fast:
            self.kernel, reason = fastest_linear_kernel(
                linear_kernel, batch_size=batch_size, width=width
            )
            logger.info("update_backend fast: matrix multiplies on %s", reason)

    @classmethod
    def for_trainer(cls, hyperparameters: BackendSettings, hidden_units: int) -> UpdateBackend:
        """The backend a trainer's hyperparameters ask for, timed on its batch and width."""
        return cls(
            hyperparameters.update_backend,
            linear_kernel=hyperparameters.linear_kernel,
            batch_size=hyperparameters.batch_size,
            width=hidden_units,
        )

    def route(self, modules: Iterable[torch.nn.Module]) -> None:
        """Puts the layers of `modules` on the fast path's kernels (nothing on `mlagents`).

        Linear layers go to oneDNN where that is the chosen kernel, Swish to SiLU. Only
        each layer's forward changes: weights, state dicts and ONNX export stay as they are.
        """
        if not self.fast:
            return
        modules = list(modules)
        if self.kernel == "onednn":
            route_linear_layers(modules)
        for module in modules:
            for layer in module.modules():
                if type(layer) is Swish:
                    layer.forward = _silu  # type: ignore[method-assign]

    def prepare(self, optimizers: Sequence[torch.optim.Optimizer]) -> None:
        """Sets each Adam to this path's implementation before an update.

        Done at every update, not once: loading a checkpoint replaces the parameter groups'
        settings with those saved, which may be the other path's; a checkpoint written by
        one path so resumes on the other with that one's Adam.
        """
        for optimizer in optimizers:
            for group in optimizer.param_groups:
                if "fused" in group:
                    group["fused"] = True if self.fast else None
                    group["foreach"] = False if self.fast else None

    def parameters_of(self, module: torch.nn.Module) -> list[torch.nn.Parameter]:
        """`module`'s parameters, listed at the first call (a network keeps its tensors)."""
        listed = self._parameter_lists.get(id(module))
        if listed is None:
            listed = self._parameter_lists[id(module)] = list(module.parameters())
        return listed

    def soft_update(self, source: torch.nn.Module, target: torch.nn.Module, tau: float) -> None:
        """target <- (1 - tau) target + tau source, parameter by parameter (SAC's target V).

        The fast path's multi-tensor version of ML-Agents' `ModelUtils.soft_update`, which the
        `mlagents` path keeps calling itself.
        """
        with torch.no_grad():
            targets = [parameter.data for parameter in self.parameters_of(target)]
            sources = [parameter.data for parameter in self.parameters_of(source)]
            torch._foreach_mul_(targets, 1.0 - tau)
            torch._foreach_add_(targets, sources, alpha=tau)
