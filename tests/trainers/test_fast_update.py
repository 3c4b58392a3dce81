"""update_backend fast: the same numbers as ML-Agents' update up to rounding, on every path."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import onnx
import pytest
import torch
from mlagents.trainers.exception import TrainerConfigError
from mlagents.trainers.torch_entities.layers import Swish
from mlagents_envs.base_env import ActionSpec, BehaviorSpec
from trainer_helpers import (
    behavior_spec,
    dqn_settings,
    image_spec,
    make_batch,
    make_dqn_optimizer,
    make_optimizer,
    save_checkpoint,
    trainer_settings,
)

from mlagents_modelreg.trainers.dqn.optimizer import _forward_groups
from mlagents_modelreg.trainers.export import LegacyOnnxSerializer, ModelRegModelSaver
from mlagents_modelreg.trainers.linear_kernels import (
    KERNEL_CACHE_VARIABLE,
    ONEDNN_MIN_ROWS,
    fastest_linear_kernel,
    onednn_available,
    onednn_linear,
    route_linear_layers,
)
from mlagents_modelreg.trainers.sac.fast_update import _weights_out_of_graph
from mlagents_modelreg.trainers.settings import SACModelRegSettings
from mlagents_modelreg.trainers.update_backend import UpdateBackend


@pytest.fixture(autouse=True)
def _kernel_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Each test keeps its timed kernel choice in its own folder, not the user's cache."""
    folder = tmp_path / "cache"
    monkeypatch.setenv(KERNEL_CACHE_VARIABLE, str(folder))
    return folder


needs_onednn = pytest.mark.skipif(not onednn_available(), reason="no oneDNN linear here")
SPEC = behavior_spec((8,))
CARTPOLE = behavior_spec((4,), discrete_branches=(2,))
PIXELS = BehaviorSpec([image_spec(40, 40, 3)], ActionSpec.create_discrete((2,)))


def _parameters(optimizer) -> dict[str, torch.Tensor]:
    return {name: tensor.detach().clone() for name, tensor in _named_tensors(optimizer)}


def _named_tensors(optimizer):
    modules = {"Policy": optimizer.policy.actor, **optimizer.get_modules()}
    for module_name, module in modules.items():
        if isinstance(module, torch.nn.Module):
            for name, tensor in module.state_dict().items():
                if tensor.is_floating_point():
                    yield f"{module_name}/{name}", tensor


def _assert_close(
    fast: dict, reference: dict, *, atol: float = 1e-4, ignore: tuple[str, ...] = ()
) -> None:
    assert fast.keys() == reference.keys()
    for name, tensor in reference.items():
        if any(part in name for part in ignore):
            continue
        torch.testing.assert_close(fast[name], tensor, atol=atol, rtol=1e-4, msg=name)


@needs_onednn
def test_onednn_linear_matches_torch_in_value_and_gradients() -> None:
    generator = torch.Generator().manual_seed(0)
    inputs = torch.randn(4, ONEDNN_MIN_ROWS // 2, 40, generator=generator, requires_grad=True)
    weight = torch.randn(30, 40, generator=generator, requires_grad=True)
    bias = torch.randn(30, generator=generator, requires_grad=True)
    expected = torch.nn.functional.linear(inputs, weight, bias)
    expected_grads = torch.autograd.grad(expected.square().sum(), (inputs, weight, bias))
    output = onednn_linear(inputs, weight, bias)
    grads = torch.autograd.grad(output.square().sum(), (inputs, weight, bias))
    torch.testing.assert_close(output, expected)
    for grad, expected_grad in zip(grads, expected_grads, strict=True):
        torch.testing.assert_close(grad, expected_grad)
    # Products that differ only by rounding, but do differ: the kernel is really another one.
    big = torch.randn(256, 256, generator=generator)
    assert not torch.equal(onednn_linear(big, big), torch.nn.functional.linear(big, big))
    # A few rows (a policy acting for a few agents) stay on torch's own: the same numbers.
    few = big[: ONEDNN_MIN_ROWS - 1]
    assert torch.equal(onednn_linear(few, big), torch.nn.functional.linear(few, big))


@needs_onednn
def test_routing_keeps_weights_copies_and_export() -> None:
    network = torch.nn.Sequential(torch.nn.Linear(4, 8), torch.nn.ReLU(), torch.nn.Linear(8, 2))
    state = copy.deepcopy(network.state_dict())
    assert route_linear_layers([network]) == 2
    assert route_linear_layers([network]) == 0
    assert all(torch.equal(v, state[k]) for k, v in network.state_dict().items())
    copied = copy.deepcopy(network)
    copied[0].weight.data.fill_(1.0)
    inputs = torch.ones(3, 4)
    assert torch.allclose(copied[0](inputs), torch.full((3, 8), 4.0) + copied[0].bias)
    traced = torch.jit.trace(network, inputs)
    assert "mkldnn" not in str(traced.graph)


def test_kernel_choice_is_explained_and_bad_names_refused() -> None:
    assert fastest_linear_kernel("torch")[0] == "torch"
    with pytest.raises(ValueError, match="expected one of"):
        fastest_linear_kernel("mkl")


@needs_onednn
def test_auto_times_once_per_machine_then_keeps_the_choice(_kernel_cache: Path) -> None:
    kernel, reason = fastest_linear_kernel("auto", batch_size=16, width=16)
    assert "the faster here" in reason and "torch" in reason and "oneDNN" in reason
    kept = json.loads((_kernel_cache / "linear_kernel.json").read_text())
    assert list(kept.values()) == [kernel] and "16x16" in next(iter(kept))
    # A later run takes the kept choice without timing, whatever the machine's load: the
    # kept value wins even where timing would now say otherwise.
    other = "torch" if kernel == "onednn" else "onednn"
    (_kernel_cache / "linear_kernel.json").write_text(json.dumps({next(iter(kept)): other}))
    kept_kernel, kept_reason = fastest_linear_kernel("auto", batch_size=16, width=16)
    assert kept_kernel == other and "timed the faster on this machine before" in kept_reason


def test_an_unwritable_cache_is_no_error(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("")
    monkeypatch.setenv(KERNEL_CACHE_VARIABLE, str(blocker / "cache"))
    kernel, reason = fastest_linear_kernel("auto", batch_size=16, width=16)
    assert kernel in ("onednn", "torch")
    if onednn_available():
        assert "not kept" in reason


def test_weights_out_of_graph_still_passes_gradients_to_the_inputs() -> None:
    network = torch.nn.Linear(3, 2)
    inputs = torch.randn(4, 3, requires_grad=True)
    with _weights_out_of_graph(list(network.parameters())):
        output = network(inputs)
    assert all(p.requires_grad for p in network.parameters())
    grad_inputs, grad_weight = torch.autograd.grad(
        output.sum(), (inputs, network.weight), allow_unused=True
    )
    assert grad_weight is None
    torch.testing.assert_close(grad_inputs, network.weight.sum(0).expand(4, 3))


def test_backend_sets_adam_for_its_path_at_every_update() -> None:
    adam = torch.optim.Adam([torch.nn.Parameter(torch.ones(2))])
    UpdateBackend("fast", linear_kernel="torch", batch_size=4, width=4).prepare([adam])
    assert adam.param_groups[0]["fused"] is True
    UpdateBackend("mlagents", linear_kernel="auto", batch_size=4, width=4).prepare([adam])
    assert adam.param_groups[0]["fused"] is None and adam.param_groups[0]["foreach"] is None
    assert adam.param_groups[0] == torch.optim.Adam([torch.ones(2)]).param_groups[0] | {
        "params": adam.param_groups[0]["params"]
    }


def test_bad_backend_keys_are_refused_naming_the_key() -> None:
    with pytest.raises(TrainerConfigError, match="update_backend: expected one of"):
        SACModelRegSettings(update_backend="compiled")
    with pytest.raises(TrainerConfigError, match="linear_kernel: expected 'auto' with"):
        SACModelRegSettings(update_backend="mlagents", linear_kernel="onednn")


def _sac_pair(tmp_path: Path, **hyperparameters):
    optimizers = []
    for backend in ("mlagents", "fast"):
        settings = trainer_settings(update_backend=backend, **hyperparameters)
        optimizers.append(make_optimizer(SPEC, settings, results_dir=str(tmp_path), seed=5))
    return optimizers


def _train(optimizer, updates: int, first_seed: int = 0) -> list[dict[str, float]]:
    stats = []
    for i in range(first_seed, first_seed + updates):
        torch.manual_seed(100 + i)
        stats.append(optimizer.update(make_batch(SPEC, seed=i), 16))
    return stats


def _source(tmp_path: Path, *, latent_q_networks: bool = False) -> Path:
    settings = trainer_settings(regularize_critic=True, latent_q_networks=latent_q_networks)
    source = make_optimizer(SPEC, settings, seed=9)
    _train(source, 3)
    return save_checkpoint(source, tmp_path / "src" / "Source", 100)


@pytest.mark.parametrize(
    "hyperparameters",
    [
        {"mode": "single"},
        {"mode": "learn", "regularizer_weight": 10.0, "regularize_critic": True},
        {"mode": "transfer", "regularizer_weight": 10.0, "regularize_critic": True},
        {
            "mode": "transfer_reuse",
            "regularize_critic": True,
            "binding_warmup_steps": 2,
            "kickstart_weight": 1.0,
            "kickstart_steps": 10,
        },
        {
            "mode": "learn",
            "regularizer_weight": 10.0,
            "regularize_critic": True,
            "latent_q_networks": True,
        },
    ],
    ids=lambda h: h["mode"] + ("-latent-q" if "latent_q_networks" in h else ""),
)
def test_fast_sac_update_matches_mlagents_update(tmp_path: Path, hyperparameters) -> None:
    if hyperparameters["mode"] != "learn" and hyperparameters["mode"] != "single":
        source = _source(tmp_path, latent_q_networks="latent_q_networks" in hyperparameters)
        hyperparameters = {**hyperparameters, "transfer_from": str(source)}
    reference, fast = _sac_pair(tmp_path, **hyperparameters)
    _assert_close(_parameters(fast), _parameters(reference), atol=0)
    reference_stats, fast_stats = _train(reference, 6), _train(fast, 6)
    _assert_close(_parameters(fast), _parameters(reference))
    for expected, got in zip(reference_stats, fast_stats, strict=True):
        assert got.keys() == expected.keys()
        for key, value in expected.items():
            assert got[key] == pytest.approx(value, rel=1e-3, abs=1e-5, nan_ok=True), key
    assert any(name.startswith("Policy/") for name in _parameters(fast))


def _resumed(checkpoint: Path, backend: str, hyperparameters: dict):
    """An optimizer loaded from `checkpoint` as ML-Agents' saver loads a resumed run."""
    settings = trainer_settings(update_backend=backend, **hyperparameters)
    resumed = make_optimizer(SPEC, settings, seed=11)
    saver = ModelRegModelSaver(settings, str(checkpoint.parent), load=True)
    saver.register(resumed.policy)
    saver.register(resumed)
    saver.initialize_or_load()
    return resumed


def test_a_checkpoint_of_one_path_resumes_on_the_other(tmp_path: Path) -> None:
    hyperparameters = {"mode": "learn", "regularizer_weight": 10.0, "regularize_critic": True}
    reference, fast = _sac_pair(tmp_path, **hyperparameters)
    _train(reference, 3)
    _train(fast, 3)
    fast_checkpoint = save_checkpoint(fast, tmp_path / "fast" / "Source", 30)
    reference_checkpoint = save_checkpoint(reference, tmp_path / "mlagents" / "Source", 30)
    _train(reference, 3, first_seed=3)
    _train(fast, 3, first_seed=3)
    on_mlagents = _resumed(fast_checkpoint, "mlagents", hyperparameters)
    on_fast = _resumed(reference_checkpoint, "fast", hyperparameters)
    for resumed in (on_mlagents, on_fast):
        _train(resumed, 3, first_seed=3)
    assert on_mlagents.policy_optimizer.param_groups[0]["fused"] is None
    assert on_fast.policy_optimizer.param_groups[0]["fused"] is True
    _assert_close(_parameters(on_mlagents), _parameters(fast))
    _assert_close(_parameters(on_fast), _parameters(reference))


@pytest.mark.parametrize(
    ("spec", "hyperparameters"),
    [
        (CARTPOLE, {"mode": "single"}),
        (CARTPOLE, {"mode": "learn", "regularizer_weight": 18.0}),
        (PIXELS, {"mode": "single", "pixel_encoder": "paper"}),
        (PIXELS, {"mode": "learn", "pixel_encoder": "paper", "regularizer_weight": 18.0}),
    ],
    ids=["single", "learn", "pixels", "pixels-learn"],
)
def test_fast_dqn_update_matches_mlagents_update(spec, hyperparameters) -> None:
    optimizers = [
        make_dqn_optimizer(spec, dqn_settings(update_backend=backend, **hyperparameters), seed=2)
        for backend in ("mlagents", "fast")
    ]
    for optimizer in optimizers:
        for i in range(5):
            torch.manual_seed(i)
            optimizer.update(make_batch(spec, seed=i), 16)
    # A bias before BatchNorm has a true gradient of 0 (the batch mean takes it out): its
    # gradient is rounding noise, which Adam scales up to steps of the learning rate, so
    # it, and the running means it shifts, are left out. Everything else agrees to 1e-4.
    before_batch_norm = ("convolutions.0.bias", "convolutions.3.bias", "convolutions.6.bias")
    _assert_close(
        _parameters(optimizers[1]),
        _parameters(optimizers[0]),
        ignore=(*before_batch_norm, "running_mean"),
    )


def test_fast_path_policy_exports_the_same_onnx_graph(tmp_path: Path) -> None:
    graphs = {}
    for backend in ("mlagents", "fast"):
        optimizer = make_optimizer(SPEC, trainer_settings(update_backend=backend), seed=1)
        LegacyOnnxSerializer(optimizer.policy).export_policy_model(str(tmp_path / backend))
        graphs[backend] = onnx.load(str(tmp_path / f"{backend}.onnx")).graph
    assert [n.op_type for n in graphs["fast"].node] == [n.op_type for n in graphs["mlagents"].node]
    assert "Sigmoid" in {n.op_type for n in graphs["fast"].node}  # Swish as Unity loads it
    fast_weights = {i.name: onnx.numpy_helper.to_array(i) for i in graphs["fast"].initializer}
    for initializer in graphs["mlagents"].initializer:
        np.testing.assert_array_equal(
            fast_weights[initializer.name], onnx.numpy_helper.to_array(initializer)
        )


def test_fast_path_swish_is_silu() -> None:
    optimizer = make_optimizer(SPEC, trainer_settings(update_backend="fast"))
    swishes = [m for m in optimizer.policy.actor.modules() if type(m) is Swish]
    assert swishes and all("forward" in vars(m) for m in swishes)
    data = torch.randn(100)
    torch.testing.assert_close(swishes[0](data), data * torch.sigmoid(data))


def test_image_groups_in_one_pass_each_give_the_same_numbers() -> None:
    optimizer = make_dqn_optimizer(PIXELS, dqn_settings(mode="single", pixel_encoder="paper"))
    network = optimizer.target_network  # eval mode: each image's result is its own
    first, second = ([torch.rand(8, 3, 40, 40)] for _ in range(2))
    batched = _forward_groups(network, [first, second, first])
    split = _forward_groups(network, [first, second, first], split_images=True)
    for (latent, q), (split_latent, split_q) in zip(batched, split, strict=True):
        assert torch.equal(latent, split_latent) and torch.equal(q, split_q)
