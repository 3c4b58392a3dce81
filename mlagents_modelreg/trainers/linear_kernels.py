"""The matrix-multiply kernel of the fast update path: oneDNN's linear layers on the CPU.

torch's fp32 `linear` on the CPU goes to MKL's sgemm, which on some processors (AMD's
with AVX-512, where MKL takes its AVX2 path) runs at half the speed of oneDNN's matrix
multiply, shipped in the same torch build (`torch.ops.mkldnn._linear_pointwise`). oneDNN has
no autograd formula for it, so `OneDNNLinearFunction` gives one: the forward and both
backward products (dx = g W, dW = g^T x) all go through oneDNN. Results differ from torch's
own `linear` by rounding only (a different summation order).

`fastest_linear_kernel` times both kernels on the update's own shapes and picks the faster,
once per machine: the choice is kept in a small JSON file (KERNEL_CACHE_VARIABLE, else
$XDG_CACHE_HOME or ~/.cache, then mlagents_modelreg/linear_kernel.json), keyed by processor,
torch version, thread count and shape, so that every later run on the machine takes the
same kernel and a seed trains the same run bit for bit, however loaded the machine was when
a run started. `route_linear_layers` makes every `torch.nn.Linear` of a network use it (its
weights and state dict stay as they are). Pure torch: nothing of ML-Agents.
"""

from __future__ import annotations

import functools
import json
import os
import platform
import time
from collections.abc import Iterable
from pathlib import Path
from typing import Any, Optional

import torch

#: The kernels `linear_kernel` may name: "torch" (torch's own linear, MKL or OpenBLAS),
#: "onednn" (oneDNN's matrix multiply), "auto" (the faster of the two, timed at start).
LINEAR_KERNELS = ("auto", "onednn", "torch")

#: Fewer rows than this go to torch's own linear even where oneDNN is chosen: a oneDNN call
#: costs about 40 us more to set up, which a policy's inference on a few agents does not win
#: back (measured: 1 row of 145 -> 256, 8 us against 45 us; even at 64 rows).
ONEDNN_MIN_ROWS = 64

#: Where the timed choice of `linear_kernel: auto` is kept (a folder); see the module's doc.
KERNEL_CACHE_VARIABLE = "MLAGENTS_MODELREG_CACHE_DIR"

#: Marks a Linear whose forward this module replaced (so routing twice changes nothing).
_ROUTED_ATTRIBUTE = "_modelreg_linear_kernel"


def _onednn_matmul(inputs: torch.Tensor, weight: torch.Tensor) -> torch.Tensor:
    """inputs @ weight.T through oneDNN: inputs (M, K), weight (N, K) -> (M, N)."""
    return torch.ops.mkldnn._linear_pointwise(inputs, weight, None, "none", [], "")


def onednn_available() -> bool:
    """Whether this torch build has oneDNN's linear operator and runs it on this CPU."""
    if not torch.backends.mkldnn.is_available():
        return False
    try:
        probe = torch.ones(2, 3)
        result = _onednn_matmul(probe, torch.ones(4, 3))
    except (RuntimeError, AttributeError, NotImplementedError):
        return False
    return bool(torch.equal(result, torch.full((2, 4), 3.0)))


class OneDNNLinearFunction(torch.autograd.Function):
    """y = x W^T + b with all three matrix products on oneDNN."""

    @staticmethod
    def forward(  # type: ignore[override]
        ctx: Any, inputs: torch.Tensor, weight: torch.Tensor, bias: Optional[torch.Tensor]
    ) -> torch.Tensor:
        ctx.save_for_backward(inputs, weight)
        ctx.has_bias = bias is not None
        return torch.ops.mkldnn._linear_pointwise(inputs, weight, bias, "none", [], "")

    @staticmethod
    def backward(  # type: ignore[override]
        ctx: Any, grad_output: torch.Tensor
    ) -> tuple[Optional[torch.Tensor], Optional[torch.Tensor], Optional[torch.Tensor]]:
        inputs, weight = ctx.saved_tensors
        grad_output = grad_output.contiguous()
        grad_inputs = grad_weight = grad_bias = None
        if ctx.needs_input_grad[0]:
            grad_inputs = _onednn_matmul(grad_output, weight.t())  # g W
        if ctx.needs_input_grad[1]:
            grad_weight = _onednn_matmul(grad_output.t(), inputs.t())  # g^T x
        if ctx.has_bias and ctx.needs_input_grad[2]:
            grad_bias = grad_output.sum(dim=0)
        return grad_inputs, grad_weight, grad_bias


def onednn_linear(
    inputs: torch.Tensor, weight: torch.Tensor, bias: Optional[torch.Tensor] = None
) -> torch.Tensor:
    """`torch.nn.functional.linear` on oneDNN where it applies, torch's own elsewhere.

    torch's own is used for anything but fp32 CPU tensors, for fewer than ONEDNN_MIN_ROWS
    rows (inference on a few agents), and while a graph is traced or exported (ONNX sees a
    plain Gemm). The choice depends on shapes only, so a run stays deterministic.
    """
    if (
        torch.jit.is_tracing()
        or torch.jit.is_scripting()
        or torch.onnx.is_in_onnx_export()
        or inputs.dtype != torch.float32
        or weight.dtype != torch.float32
        or inputs.device.type != "cpu"
        or inputs.numel() < ONEDNN_MIN_ROWS * inputs.shape[-1]
    ):
        return torch.nn.functional.linear(inputs, weight, bias)
    leading = inputs.shape[:-1]
    flat = inputs.reshape(-1, inputs.shape[-1])
    if not flat.is_contiguous():
        flat = flat.contiguous()
    output = OneDNNLinearFunction.apply(flat, weight, bias)
    return output.reshape(*leading, weight.shape[0])


def _routed_forward(layer: torch.nn.Linear, inputs: torch.Tensor) -> torch.Tensor:
    return onednn_linear(inputs, layer.weight, layer.bias)


def route_linear_layers(modules: Iterable[torch.nn.Module]) -> int:
    """Makes every torch.nn.Linear in `modules` compute on oneDNN; returns how many.

    Only the layer's forward changes (an attribute of the instance): parameters, state dict,
    checkpoints and ONNX export are untouched, and `copy.deepcopy` of a network keeps the
    routing. Layers already routed are left as they are.
    """
    routed = 0
    for module in modules:
        for layer in module.modules():
            if type(layer) is torch.nn.Linear and not getattr(layer, _ROUTED_ATTRIBUTE, False):
                layer.forward = functools.partial(_routed_forward, layer)  # type: ignore[method-assign]
                setattr(layer, _ROUTED_ATTRIBUTE, True)
                routed += 1
    return routed


def _seconds_per_call(kernel: Any, inputs: torch.Tensor, weight: torch.Tensor) -> float:
    """Best of 5 rounds, forward and backward, of one kernel on one shape."""
    inputs = inputs.clone().requires_grad_(True)
    weight = weight.clone().requires_grad_(True)
    best = float("inf")
    for _ in range(6):
        start = time.perf_counter()
        for _ in range(8):
            kernel(inputs, weight).sum().backward()
        best = min(best, time.perf_counter() - start)
    return best / 8


def fastest_linear_kernel(
    requested: str, *, batch_size: int = 256, width: int = 256
) -> tuple[str, str]:
    """The kernel to use and why, for `linear_kernel: requested`.

    Args:
        requested: One of LINEAR_KERNELS.
        batch_size: Rows of the timed product (the update's batch).
        width: Inputs and outputs of the timed layer (the networks' hidden units).

    Returns:
        ("onednn" or "torch", a one-line reason to log).

    Raises:
        ValueError: `requested` is "onednn" and this torch build or CPU has no oneDNN.
    """
    if requested not in LINEAR_KERNELS:
        raise ValueError(f"linear_kernel: expected one of {LINEAR_KERNELS}, got {requested!r}")
    if requested == "torch":
        return "torch", "torch's own linear (linear_kernel: torch)"
    if not onednn_available():
        if requested == "onednn":
            raise ValueError(
                "linear_kernel: expected a torch build with oneDNN on this CPU, got "
                f"torch {torch.__version__} without it; use linear_kernel: auto or torch"
            )
        return "torch", "torch's own linear (this torch build has no oneDNN linear here)"
    if requested == "onednn":
        return "onednn", "oneDNN's linear (linear_kernel: onednn)"
    key = _machine_key(batch_size, width)
    cache = _kernel_cache_path()
    kept = _read_cache(cache).get(key)
    if kept in ("onednn", "torch"):
        return kept, f"{_KERNEL_NAMES[kept]}, timed the faster on this machine before ({cache})"
    generator = torch.Generator().manual_seed(0)
    inputs = torch.randn(batch_size, width, generator=generator)
    weight = torch.randn(width, width, generator=generator)
    own = _seconds_per_call(torch.nn.functional.linear, inputs, weight)
    onednn = _seconds_per_call(onednn_linear, inputs, weight)
    kernel = "onednn" if onednn < own else "torch"
    kept_where = _write_cache(cache, key, kernel)
    return kernel, (
        f"{_KERNEL_NAMES[kernel]}, the faster here ({batch_size}x{width}x{width} forward+"
        f"backward: torch {own * 1e6:.0f} us, oneDNN {onednn * 1e6:.0f} us; {kept_where})"
    )


_KERNEL_NAMES = {"onednn": "oneDNN's linear", "torch": "torch's own linear"}


def _processor() -> str:
    """The processor's model name (Linux), else what the platform module says."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _machine_key(batch_size: int, width: int) -> str:
    return (
        f"{_processor()} | torch {torch.__version__} | {torch.get_num_threads()} threads | "
        f"{batch_size}x{width}"
    )


def _kernel_cache_path() -> Path:
    folder = os.environ.get(KERNEL_CACHE_VARIABLE) or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"),
        "mlagents_modelreg",
    )
    return Path(folder) / "linear_kernel.json"


def _read_cache(path: Path) -> dict[str, str]:
    """The kept choices; none where the file is missing or unreadable (timed again)."""
    try:
        kept = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return kept if isinstance(kept, dict) else {}


def _write_cache(path: Path, key: str, kernel: str) -> str:
    """Keeps a choice (atomically); says where, or why not (a read-only home is no error)."""
    kept = _read_cache(path)
    kept[key] = kernel
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        partial = path.with_name(f".{path.name}.{os.getpid()}")
        partial.write_text(json.dumps(kept, indent=1, sort_keys=True), encoding="utf-8")
        os.replace(partial, path)
    except OSError as error:
        return f"not kept: {error}; each run times it again"
    return f"kept in {path}"
