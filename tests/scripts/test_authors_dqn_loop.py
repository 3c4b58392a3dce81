"""docs/results/cartpole/authors_dqn_loop.py: the authors' pixel DQN loop on our CartPole frames."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest
import torch

SCRIPT = (
    Path(__file__).resolve().parents[2] / "docs" / "results" / "cartpole" / "authors_dqn_loop.py"
)

pytest.importorskip("pygame")


def _load():
    spec = importlib.util.spec_from_file_location("authors_dqn_loop", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_a_seed_trains_and_repeats_itself() -> None:
    loop = _load()
    settings = loop.Settings(batch_size=8)
    first = loop.run_seed("CartPolePixelsV0", 3, 4, settings)
    again = loop.run_seed("CartPolePixelsV0", 3, 4, settings)
    assert len(first) == 4
    assert all(1.0 <= value <= 200.0 for value in first)
    assert first == again


class _ConstantQ(torch.nn.Module):
    """A target network whose Q-values are (10, 3) for every state."""

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        return torch.tensor([[10.0, 3.0]]).expand(len(images), 2)


@pytest.mark.parametrize(("terminal", "bootstrap"), [(True, 0.0), (False, 0.5 * 10.0)])
def test_the_td_target_bootstraps_from_the_target_networks_max_unless_terminal(
    terminal: bool, bootstrap: float
) -> None:
    loop = _load()
    settings = loop.Settings(batch_size=2, gamma=0.5)
    torch.manual_seed(0)
    online = loop.PixelQNetwork((3, 40, 90), 2, settings)
    states = torch.randn(2, 3, 40, 90)
    memory = loop.deque(
        loop.Transition(state[None], 1, None if terminal else state[None], 1.0) for state in states
    )
    with torch.no_grad():  # train mode: the same batch statistics as the update's pass
        chosen = online(states)[:, 1:]
    optimizer = torch.optim.SGD(online.parameters(), lr=0.0)
    loss = loop.optimize(online, _ConstantQ(), optimizer, memory, loop.random.Random(0), settings)
    expected = torch.nn.functional.smooth_l1_loss(chosen, torch.full((2, 1), 1.0 + bootstrap))
    assert loss == pytest.approx(expected.item(), rel=1e-5)


def test_gradients_are_clamped_element_wise() -> None:
    loop = _load()
    settings = loop.Settings(batch_size=2, gradient_clamp=1e-4)
    online = loop.PixelQNetwork((3, 40, 90), 2, settings)
    states = torch.randn(2, 3, 40, 90)
    memory = loop.deque(loop.Transition(state[None], 0, None, 100.0) for state in states)
    optimizer = torch.optim.SGD(online.parameters(), lr=1.0)
    before = [parameter.detach().clone() for parameter in online.parameters()]
    loop.optimize(online, _ConstantQ(), optimizer, memory, loop.random.Random(0), settings)
    steps = [
        (parameter - old).abs().max().item()
        for parameter, old in zip(online.parameters(), before, strict=True)
    ]
    assert max(steps) <= 1e-4 + 1e-6  # float32 rounding of parameter - old
    assert max(steps) > 0


def test_main_writes_a_curve_and_skips_it_the_next_time(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    loop = _load()
    assert loop.main(["--seeds", "0", "--episodes", "2", "--out-dir", str(tmp_path)]) == 0
    path = tmp_path / "CartPolePixelsV0-authorsloop-s0.csv"
    lines = path.read_text().splitlines()
    assert lines[0] == "episodes,return"
    assert [line.split(",")[0] for line in lines[1:]] == ["1", "2"]
    assert loop.main(["--seeds", "0", "--episodes", "2", "--out-dir", str(tmp_path)]) == 0
    assert "skipped" in capsys.readouterr().out
    assert path.read_text().splitlines() == lines


def test_an_unknown_launcher_is_named(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    loop = _load()
    with pytest.raises(SystemExit):
        loop.main(["--launcher", "NoSuchEnv", "--out-dir", str(tmp_path)])
    assert "--launcher: expected a launcher under envs/, got 'NoSuchEnv'" in capsys.readouterr().err


def test_a_variant_launcher_needs_a_tag(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    loop = _load()
    with pytest.raises(SystemExit):
        loop.main(["--launcher", "variants/bicubic/CartPolePixelsV0", "--out-dir", str(tmp_path)])
    assert "--tag: expected a tag for the variant launcher" in capsys.readouterr().err


def _source_checkpoint(path: Path, latent_size: int = 16) -> Path:
    from mlagents_modelreg.method.regularizer import LatentDynamicsModel
    from mlagents_modelreg.trainers.checkpoint import DYNAMICS_MODULE

    model = LatentDynamicsModel(latent_size, num_discrete_actions=2)
    torch.save({DYNAMICS_MODULE: model.state_dict(), "Policy": {}}, path)
    return path


def test_the_transfer_loss_adds_lambda_times_the_frozen_models_losses(tmp_path: Path) -> None:
    from mlagents_modelreg.method.regularizer import latent_dynamics_losses

    loop = _load()
    settings = loop.Settings(batch_size=2, gamma=0.5, regularizer_weight=3.0)
    model = loop.load_source_model(_source_checkpoint(tmp_path / "c.pt"), 16, 2)
    assert not any(parameter.requires_grad for parameter in model.parameters())
    torch.manual_seed(0)
    online = loop.PixelQNetwork((3, 40, 90), 2, settings)
    states, next_states = torch.randn(2, 3, 40, 90), torch.randn(2, 3, 40, 90)
    memory = loop.deque(
        loop.Transition(s[None], 1, n[None], 1.0) for s, n in zip(states, next_states, strict=True)
    )
    with torch.no_grad():
        chosen = online(states)[:, 1:]
        losses = latent_dynamics_losses(
            model,
            online.encode(states),
            torch.tensor([1, 1]),
            online.encode(next_states),
            torch.ones(2),
            loss="huber",
        )
    td = torch.nn.functional.smooth_l1_loss(chosen, torch.full((2, 1), 1.0 + 0.5 * 10.0))
    optimizer = torch.optim.SGD(online.parameters(), lr=0.0)
    loss = loop.optimize(
        online, _ConstantQ(), optimizer, memory, loop.random.Random(0), settings, model
    )
    expected = td + 3.0 * (losses.transition + losses.reward)
    assert loss == pytest.approx(expected.item(), rel=1e-5)


def test_a_transfer_run_starts_from_the_single_runs_network(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    loop = _load()
    initial: list[list[torch.Tensor]] = []
    adam = torch.optim.Adam

    def recording_adam(parameters, **kwargs):
        parameters = list(parameters)
        initial.append([parameter.detach().clone() for parameter in parameters])
        return adam(parameters, **kwargs)

    monkeypatch.setattr(loop.torch.optim, "Adam", recording_adam)
    settings = loop.Settings(batch_size=8)
    loop.run_seed("CartPolePixelsV0", 1, 1, settings)
    loop.run_seed("CartPolePixelsV0", 1, 1, settings, source=_source_checkpoint(tmp_path / "c.pt"))
    single, transfer = initial
    assert len(single) == len(transfer) > 0
    assert all(torch.equal(a, b) for a, b in zip(single, transfer, strict=True))


def test_a_source_without_a_latent_model_is_refused(tmp_path: Path) -> None:
    loop = _load()
    path = tmp_path / "bad.pt"
    torch.save({"Policy": {}}, path)
    with pytest.raises(SystemExit, match="expected a checkpoint with 'Optimizer:latent_dynamics'"):
        loop.load_source_model(path, 16, 2)
    with pytest.raises(SystemExit, match="size mismatch"):
        loop.load_source_model(_source_checkpoint(tmp_path / "c8.pt", latent_size=8), 16, 2)


def test_transfer_runs_need_a_tag(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    loop = _load()
    with pytest.raises(SystemExit):
        loop.main(["--source", str(tmp_path / "s{seed}.pt"), "--out-dir", str(tmp_path)])
    assert "--tag: expected a tag for the transfer runs" in capsys.readouterr().err
