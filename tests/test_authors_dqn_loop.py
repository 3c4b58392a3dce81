"""scripts/authors_dqn_loop.py: the authors' pixel DQN loop on the package's CartPole frames."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest
import torch

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "authors_dqn_loop.py"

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
