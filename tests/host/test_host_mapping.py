"""How the host maps an env onto behaviours: VectorEnvs, MultiBehaviorEnvs and refusals."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pytest
from fixtures.parallel_envs import HuntEnv
from fixtures.tiny_envs import TinyEnv
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, SyncVectorEnv

from mlagents_modelreg.envs.pettingzoo_env import PettingZooBehaviors
from mlagents_modelreg.host.behaviors import BehaviorSpaces, BehaviorStep, MultiBehaviorEnv
from mlagents_modelreg.host.errors import HostError
from mlagents_modelreg.host.mapping import serve_as_behaviors
from mlagents_modelreg.host.vector_behavior import VectorEnvBehavior


def _vector(copies: int = 3, **kwargs: object) -> SyncVectorEnv:
    return SyncVectorEnv([lambda: TinyEnv(**kwargs)] * copies, **_next_step())


def _next_step() -> dict:
    return {"autoreset_mode": AutoresetMode.NEXT_STEP}


class _Named(MultiBehaviorEnv):
    """A MultiBehaviorEnv with the given behaviour names; records whether it was closed."""

    def __init__(self, *names: str) -> None:
        box = spaces.Box(-1, 1, (2,))
        self.behaviors = tuple(BehaviorSpaces(n, box, spaces.Discrete(2)) for n in names)
        self.closed = False

    def reset(self, *, seed: int | None = None) -> dict[str, BehaviorStep]:
        return {}

    def step(self, actions: Mapping[str, np.ndarray]) -> dict[str, BehaviorStep]:
        return {}

    def close(self) -> None:
        self.closed = True


def test_a_vector_env_is_one_behaviour_named_after_the_launcher() -> None:
    served = serve_as_behaviors("Tiny", _vector())
    assert isinstance(served.env, VectorEnvBehavior)
    (adapter,) = served.adapters
    assert adapter.behavior == "Tiny" and adapter.actions.continuous_size == 2
    assert len(served.env.reset(seed=0)["Tiny"].agent_ids) == 3


def test_a_multi_behaviour_env_names_its_behaviours() -> None:
    env = PettingZooBehaviors("Hunt", [HuntEnv])
    served = serve_as_behaviors("Hunt", env)
    assert served.env is env
    assert [a.behavior for a in served.adapters] == ["Hunt_hunter", "Hunt_prey"]
    assert served.adapters[1].actions.discrete_branches == (3,)


def test_png_images_are_chosen_for_every_behaviour() -> None:
    image = spaces.Box(0, 255, (4, 5, 3), np.uint8)
    env = _Named("A", "B")
    env.behaviors = tuple(BehaviorSpaces(b.name, image, b.action_space) for b in env.behaviors)
    served = serve_as_behaviors("Cam", env, png_images=True)
    assert [a.observations[0].header.png for a in served.adapters] == [True, True]


@pytest.mark.parametrize(
    ("env", "message"),
    [
        (
            [1, 2],
            "behaviour 'L': factory: expected a gymnasium.vector.VectorEnv or a "
            "MultiBehaviorEnv, got a list",
        ),
        (
            _Named(),
            "behaviour 'L': behaviors: expected one or more distinct behaviour names, got []",
        ),
        (
            _Named("A", "A"),
            "behaviour 'L': behaviors: expected one or more distinct behaviour names, "
            "got ['A', 'A']",
        ),
        (
            SyncVectorEnv([TinyEnv] * 2, autoreset_mode=AutoresetMode.SAME_STEP),
            "behaviour 'L': autoreset_mode: expected AutoresetMode.NEXT_STEP (the only one "
            "supported), got",
        ),
        (
            _vector(action_space=spaces.Dict({"a": spaces.Discrete(2)})),
            "behaviour 'L': action space: expected a rank-1 Box, a Discrete or a rank-1 "
            "MultiDiscrete, got Dict",
        ),
    ],
)
def test_an_env_the_host_cannot_serve_is_refused_and_closed(env: object, message: str) -> None:
    with pytest.raises(HostError) as raised:
        serve_as_behaviors("L", env)
    assert str(raised.value).startswith(message)
    if isinstance(env, _Named):
        assert env.closed
    if isinstance(env, SyncVectorEnv):
        assert env.closed
