"""The env spec file: keys of each kind, round trips, old spellings and refused values."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest

from mlagents_modelreg.launchers.spec import (
    SPEC_KEYS,
    EnvSpec,
    EnvSpecError,
    WrapperSpec,
    load_spec,
    spec_path_for,
)

BALL = "mlagents_modelreg.envs.ball3d:make_ball3d"


def test_spec_file_round_trip(tmp_path: Path) -> None:
    path = tmp_path / "Tiny.env.yaml"
    path.write_text(
        "id: TinyDiscrete-v0\nwrappers: [{name: stack_frames, kwargs: {num_stack: 2}}]\ncopies: 3\n"
    )
    spec = load_spec(path)
    assert spec == EnvSpec(
        "TinyDiscrete-v0", wrappers=(WrapperSpec("stack_frames", {"num_stack": 2}),), copies=3
    )
    assert EnvSpec.from_dict(spec.to_dict()) == spec
    assert spec.per_build == 3


def test_a_factory_spec_names_a_function_and_the_areas_of_a_build(tmp_path: Path) -> None:
    path = tmp_path / "Ball.env.yaml"
    path.write_text(
        f"kind: factory\nfactory: {BALL}\nkwargs: {{reset_ball_spin: true}}\nareas_per_build: 12\n"
    )
    spec = load_spec(path)
    assert spec == EnvSpec(
        kind="factory", factory=BALL, kwargs={"reset_ball_spin": True}, areas_per_build=12
    )
    assert spec.per_build == 12 and spec.summary() == f"factory {BALL}"
    assert spec.to_dict() == {
        "kind": "factory",
        "factory": BALL,
        "kwargs": {"reset_ball_spin": True},
        "areas_per_build": 12,
    }
    assert EnvSpec.from_dict(spec.to_dict()) == spec
    assert load_spec(_write(tmp_path, f"kind: factory\nfactory: {BALL}\n")).areas_per_build == 1


def test_a_spec_file_writes_the_keys_of_its_kind_only() -> None:
    pettingzoo = EnvSpec("fixtures.parallel_envs", kind="pettingzoo", teams={})
    assert list(pettingzoo.to_dict()) == ["kind", "id", "kwargs", "copies", "teams"]
    assert list(EnvSpec("Tiny-v0").to_dict()) == ["kind", "id", "kwargs", "wrappers", "copies"]


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "My.env.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            f"kind: factory\nfactory: {BALL}\nid: Tiny-v0\n",
            "id: expected only with kind gymnasium or pettingzoo, got kind 'factory'",
        ),
        (
            f"kind: factory\nfactory: {BALL}\ncopies: 12\n",
            "copies: expected only with kind gymnasium or pettingzoo, got kind 'factory'",
        ),
        (
            f"kind: factory\nfactory: {BALL}\nwrappers: [more_sensor]\n",
            "wrappers: expected only with kind gymnasium, got kind 'factory'",
        ),
        (
            f"kind: factory\nfactory: {BALL}\nteams: {{A: [a_0]}}\n",
            "teams: expected only with kind pettingzoo, got kind 'factory'",
        ),
        (
            "id: Tiny-v0\nareas_per_build: 12\n",
            "areas_per_build: expected only with kind factory, got kind 'gymnasium'",
        ),
        (
            f"kind: pettingzoo\nid: fixtures.parallel_envs\nfactory: {BALL}\n",
            "factory: expected only with kind factory, got kind 'pettingzoo'",
        ),
        (
            "kind: factory\nareas_per_build: 12\n",
            "factory: expected an import path 'package.module:function', got None",
        ),
        (
            "kind: factory\nfactory: mlagents_modelreg.envs.ball3d\n",
            "factory: expected an import path 'package.module:function', got "
            "'mlagents_modelreg.envs.ball3d'",
        ),
        (
            f"kind: factory\nfactory: {BALL}\nareas_per_build: 0\n",
            "areas_per_build: expected an integer >= 1, got 0",
        ),
        (
            f"kind: factory\nfactory: {BALL}\nareas_per_build: true\n",
            "areas_per_build: expected an integer >= 1, got True",
        ),
        (
            f"kind: factory\nfactory: {BALL}\nkwargs: {{seed: 3, num_areas: 2}}\n",
            "kwargs: expected no 'num_areas' or 'seed' with kind factory (the host passes "
            "them), got ['num_areas', 'seed']",
        ),
        (f"kind: factory\nfactory: {BALL}\nareas: 12\n", "unknown keys ['areas']"),
    ],
)
def test_factory_keys_are_refused_naming_the_file_and_the_key(
    tmp_path: Path, text: str, message: str
) -> None:
    path = _write(tmp_path, text)
    with pytest.raises(EnvSpecError) as raised:
        load_spec(path)
    assert str(raised.value).startswith(f"{path}: ")
    assert message in str(raised.value)


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"id": "Tiny-v0", "copies": 0}, "copies: expected an integer >= 1, got 0$"),
        ({"id": ""}, "id: expected a non-empty string, got ''$"),
        (
            {"id": "Tiny-v0", "kind": "unity"},
            r"kind: expected one of \['gymnasium', 'pettingzoo', 'factory'\], got 'unity'$",
        ),
        (
            {"id": "Tiny-v0", "seed": 1},
            r"expected the keys \['kind', 'id', 'kwargs', 'wrappers', 'copies', 'behaviors', "
            r"'teams', 'factory', 'areas_per_build'\], got unknown keys \['seed'\]$",
        ),
        (
            {"id": "Tiny-v0", "kwargs": [1]},
            r"kwargs: expected a mapping with string keys, got \[1\]$",
        ),
        (
            {"id": "Tiny-v0", "wrappers": "more_sensor"},
            "wrappers: expected a list, got 'more_sensor'$",
        ),
        (
            {"id": "Tiny-v0", "wrappers": [{"kwargs": {}}]},
            r"wrappers\[0\]: expected a wrapper name or \{name: \.\.\., kwargs: \{\.\.\.\}\}, "
            r"got \{'kwargs': \{\}\}$",
        ),
        (
            {"id": "m", "kind": "pettingzoo", "wrappers": ["x"]},
            "wrappers: expected only with kind gymnasium, got kind 'pettingzoo'$",
        ),
    ],
)
def test_malformed_specs_are_refused_quoting_the_value(data: dict, message: str) -> None:
    with pytest.raises(EnvSpecError, match=r"^my\.env\.yaml: " + message):
        EnvSpec.from_dict(data, source="my.env.yaml")


def test_the_spec_keys_are_those_of_every_kind() -> None:
    assert set(SPEC_KEYS) == {
        "kind",
        "id",
        "factory",
        "kwargs",
        "wrappers",
        "copies",
        "areas_per_build",
        "behaviors",
        "teams",
    }


def test_an_empty_wrappers_list_of_an_older_pettingzoo_spec_still_loads(tmp_path: Path) -> None:
    path = _write(tmp_path, "kind: pettingzoo\nid: fixtures.parallel_envs\nwrappers: []\n")
    assert load_spec(path) == EnvSpec("fixtures.parallel_envs", kind="pettingzoo")
    with pytest.raises(EnvSpecError, match="teams: expected only with kind pettingzoo"):
        load_spec(_write(tmp_path, "id: Tiny-v0\nteams: {}\n"))  # {} is a value: no teams


_AGENTS = "{Pack: [hunter_0, hunter_1], Prey: [prey_0]}"


def test_the_old_behaviours_key_loads_the_same_with_a_deprecation_warning(
    tmp_path: Path,
) -> None:
    new = tmp_path / "New.env.yaml"
    new.write_text(f"kind: pettingzoo\nid: fixtures.parallel_envs\nbehaviors: {_AGENTS}\n")
    old = tmp_path / "Old.env.yaml"
    old.write_text(f"kind: pettingzoo\nid: fixtures.parallel_envs\nbehaviours: {_AGENTS}\n")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        spec = load_spec(new)
    assert not [w for w in caught if issubclass(w.category, FutureWarning)]
    assert spec.behaviours == {"Pack": ("hunter_0", "hunter_1"), "Prey": ("prey_0",)}
    with pytest.warns(FutureWarning) as record:
        assert load_spec(old) == spec
    assert [str(w.message) for w in record] == [
        f"{old}: the key 'behaviours:' is deprecated; rename it to 'behaviors:' "
        "(as ML-Agents spells it)"
    ]
    assert "behaviors" in spec.to_dict() and "behaviours" not in spec.to_dict()


def test_a_spec_with_both_spellings_of_behaviors_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "Both.env.yaml"
    path.write_text(
        f"kind: pettingzoo\nid: fixtures.parallel_envs\nbehaviors: {_AGENTS}\n"
        f"behaviours: {_AGENTS}\n"
    )
    with pytest.raises(EnvSpecError) as raised:
        load_spec(path)
    assert str(raised.value) == (
        f"{path}: behaviors: expected either 'behaviors:' or its old spelling 'behaviours:', "
        "got both keys"
    )


def test_unreadable_or_invalid_spec_files_are_refused(tmp_path: Path) -> None:
    with pytest.raises(EnvSpecError, match="cannot be read"):
        load_spec(tmp_path / "missing.env.yaml")
    bad = tmp_path / "bad.env.yaml"
    bad.write_text("id: [unclosed\n")
    with pytest.raises(
        EnvSpecError, match=r"bad\.env\.yaml: expected valid YAML, got a parse error"
    ):
        load_spec(bad)


def test_the_spec_of_a_launcher_is_beside_it() -> None:
    assert spec_path_for(Path("envs") / "3DBall") == Path("envs") / "3DBall.env.yaml"
