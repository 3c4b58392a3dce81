"""The host's --factory: imported by path, given areas_per_build x num_areas, errors worded."""

from __future__ import annotations

import pytest
from fixtures import tiny_envs

from mlagents_modelreg.host import env_factory
from mlagents_modelreg.host.errors import HostError

TINY = "fixtures.tiny_envs:tiny_vector"


@pytest.mark.parametrize(
    ("num_areas", "areas_per_build", "areas"), [(0, 1, 1), (1, 1, 1), (3, 1, 3), (2, 4, 8)]
)
def test_the_factory_gets_areas_per_build_times_num_areas(
    monkeypatch: pytest.MonkeyPatch, num_areas: int, areas_per_build: int, areas: int
) -> None:
    monkeypatch.setattr(tiny_envs, "factory_calls", [])
    env = env_factory.make_env(
        TINY, "Tiny", num_areas=num_areas, seed=7, areas_per_build=areas_per_build
    )
    assert env.num_envs == areas
    assert tiny_envs.factory_calls == [{"name": "Tiny", "num_areas": areas, "seed": 7}]


@pytest.mark.parametrize(
    ("path", "message"),
    [
        (None, "behaviour 'Tiny': --factory: expected the 'package.module:function' that builds"),
        ("fixtures.tiny_envs", "behaviour 'Tiny': --factory: expected 'package.module:function', "),
        ("no_such_package_xyz:make", "behaviour 'Tiny': --factory: 'no_such_package_xyz:make' "),
        ("fixtures.tiny_envs:nothing", "--factory: 'fixtures.tiny_envs:nothing' cannot be"),
        ("fixtures.tiny_envs:factory_calls", "--factory: expected a callable, got a list"),
    ],
)
def test_a_factory_that_cannot_be_imported_is_refused(path: str | None, message: str) -> None:
    with pytest.raises(HostError) as raised:
        env_factory.make_env(path, "Tiny", num_areas=1, seed=0)
    assert message in str(raised.value)


def test_areas_per_build_below_one_is_refused() -> None:
    with pytest.raises(HostError, match="--areas-per-build: expected an integer >= 1, got 0"):
        env_factory.make_env(TINY, "Tiny", num_areas=1, seed=0, areas_per_build=0)
