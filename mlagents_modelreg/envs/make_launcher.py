"""Writes a launcher that mlagents-learn's ``--env=`` can start, for any gymnasium environment.

``python -m mlagents_modelreg.envs.make_launcher NAME --gym-id ID [options]`` writes two files:
``envs/NAME``, an executable POSIX sh script that starts the environment host as a Unity
build would be started, and ``envs/NAME.env.yaml``, the env spec it serves (see
:mod:`mlagents_modelreg.envs.gym_factory`). NAME is also the behaviour name in trainer configs.

Examples::

    python -m mlagents_modelreg.envs.make_launcher HalfCheetahMoreSensor \\
        --gym-id HalfCheetah-v5 --wrapper more_sensor
    python -m mlagents_modelreg.envs.make_launcher CartPolePixels --gym-id CartPole-v1 \\
        --wrapper 'vec_to_pixel:{"crop": [160, 0, 160, 360], "center_on": "cartpole",
                                 "resize": [40, 90], "difference": true}'
    python -m mlagents_modelreg.envs.make_launcher Pursuit \\
        --pettingzoo pettingzoo.sisl.pursuit_v5 --kwargs '{"max_cycles": 500}'
    python -m mlagents_modelreg.envs.make_launcher KnightsArchersZombies \\
        --pettingzoo pettingzoo.butterfly.knights_archers_zombies_v11 \\
        --behaviors '{"Archer": ["archer_0", "archer_1"], "Knight": ["knight_0", "knight_1"]}'

By default the environment is built once first, so a spec that cannot launch is refused
before anything is written; the observation and action shapes are printed.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import stat
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml

from mlagents_modelreg.envs.gym_factory import (
    SPEC_ENV_VAR,
    SPEC_SUFFIX,
    EnvSpec,
    EnvSpecError,
    WrapperSpec,
    load_spec,
    make_vector_env,
)
from mlagents_modelreg.host.errors import HostError

PACKAGE_ROOT = Path(__file__).resolve().parents[2]
"""The folder that holds the ``mlagents_modelreg`` package (the checkout's root)."""
_NAME = re.compile(r"[A-Za-z0-9_-]+")
_FACTORY = "mlagents_modelreg.envs.gym_factory:make_from_spec"

_LAUNCHER = """\
#!/bin/sh
# mlagents-learn runs this file as if it were a Unity build: --env={env_arg}.
# It serves the environment that {spec_name} beside it describes.
# Written by `python -m mlagents_modelreg.envs.make_launcher`: edit the spec, not this file.
# Python: $MLAGENTS_MODELREG_PYTHON (set by the trainer plugin), else the repository's .venv,
# else python3. The repository root goes on PYTHONPATH so an uninstalled checkout works too.
here=$(CDPATH= cd -- "$(dirname -- "$0")" && pwd)
root=$(CDPATH= cd -- "$here/{root}" && pwd)
if [ -n "${{MLAGENTS_MODELREG_PYTHON:-}}" ]; then
    python=$MLAGENTS_MODELREG_PYTHON
elif [ -x "$root/.venv/bin/python" ]; then
    python=$root/.venv/bin/python
else
    python=python3
fi
PYTHONPATH="$root${{PYTHONPATH:+:$PYTHONPATH}}"
{spec_var}="$here/{spec_name}"
export PYTHONPATH {spec_var}
exec "$python" -m mlagents_modelreg.host {name} --factory {factory} "$@"
"""


def launcher_text(name: str, directory: Path) -> str:
    """The sh launcher of ``directory/name``; what it serves is in ``name.env.yaml`` beside it.

    Args:
        name: Launcher and behaviour name.
        directory: Where it will be written; the checkout's root is found relative to it.

    Returns:
        The script.
    """
    root = os.path.relpath(PACKAGE_ROOT, directory.resolve())
    env_arg = os.path.relpath(directory.resolve() / name, PACKAGE_ROOT)
    return _LAUNCHER.format(
        env_arg=env_arg if not env_arg.startswith("..") else name,
        spec_name=name + SPEC_SUFFIX,
        root=root,
        spec_var=SPEC_ENV_VAR,
        name=name,
        factory=_FACTORY,
    )


def spec_text(name: str, spec: EnvSpec, comment: str = "") -> str:
    """The YAML spec file of a launcher, with a header comment.

    Args:
        name: Launcher name.
        spec: The spec.
        comment: Text for the header (what the environment is for), one or more lines.

    Returns:
        The file's text.
    """
    lines = [line.rstrip() for line in comment.strip().splitlines()]
    comment_block = "".join(f"# {line}\n" if line else "#\n" for line in lines)
    header = (comment_block + "#\n" if comment_block else "") + (
        f"# Env spec of the launcher {name} beside this file. Behaviour name: {name!r}\n"
        "# (a PettingZoo env whose agents form several groups: one name per group).\n"
        "# Keys: kind (gymnasium | pettingzoo), id, kwargs, wrappers, copies, and for pettingzoo\n"
        "# behaviors and teams; see mlagents_modelreg/envs/gym_factory.py and\n"
        "# mlagents_modelreg/envs/pettingzoo_groups.py.\n"
        "# `python -m mlagents_modelreg.envs.describe` prints the shapes the trainer sees.\n"
    )
    return header + yaml.safe_dump(spec.to_dict(), sort_keys=False, default_flow_style=None)


def write_launcher(
    name: str, spec: EnvSpec, directory: Path, *, comment: str = "", force: bool = False
) -> tuple[Path, Path]:
    """Writes ``directory/name`` (executable) and ``directory/name.env.yaml``.

    Args:
        name: Launcher and behaviour name (letters, digits, ``_`` and ``-``).
        spec: What it serves.
        directory: Target folder, created if needed.
        comment: Header text of the spec file.
        force: Replace existing files.

    Returns:
        The launcher's and the spec's paths.

    Raises:
        ValueError: The name is not allowed.
        FileExistsError: A file exists and force is False.
    """
    if not _NAME.fullmatch(name):
        raise ValueError(f"launcher name: expected letters, digits, '_' and '-', got {name!r}")
    directory.mkdir(parents=True, exist_ok=True)
    launcher, spec_file = directory / name, directory / (name + SPEC_SUFFIX)
    for path in (launcher, spec_file):
        if path.exists() and not force:
            raise FileExistsError(f"{path} exists; pass --force to replace it")
    spec_file.write_text(spec_text(name, spec, comment), encoding="utf-8")
    launcher.write_text(launcher_text(name, directory), encoding="utf-8")
    mode = launcher.stat().st_mode
    launcher.chmod(mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    return launcher, spec_file


def parse_wrapper(text: str) -> WrapperSpec:
    """Reads ``--wrapper NAME`` or ``--wrapper 'NAME:{"key": value}'`` (kwargs as JSON).

    Args:
        text: The option's value; NAME may be an import path ``package.module:Class``.

    Returns:
        The wrapper spec.

    Raises:
        ValueError: The kwargs are not a JSON object.
    """
    name, brace, rest = text.partition(":{")
    if not brace:
        return WrapperSpec(text)
    kwargs = _json_object(f"--wrapper {text!r}", "{" + rest)
    return WrapperSpec(name, kwargs)


def _json_object(what: str, text: str) -> dict[str, Any]:
    try:
        value = json.loads(text)
    except json.JSONDecodeError as error:
        raise ValueError(f"{what}: expected a JSON object, got invalid JSON ({error})") from error
    if not isinstance(value, dict):
        raise ValueError(f"{what}: expected a JSON object, got {value!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    """The command line."""
    parser = argparse.ArgumentParser(
        prog="python -m mlagents_modelreg.envs.make_launcher",
        description="Write envs/NAME and envs/NAME.env.yaml, serving a gymnasium or "
        "PettingZoo environment to mlagents-learn --env=envs/NAME.",
        allow_abbrev=False,
    )
    parser.add_argument("name", help="launcher name, also the behaviour name")
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--gym-id", help="gymnasium id, e.g. HalfCheetah-v5")
    source.add_argument(
        "--pettingzoo", metavar="MODULE", help="module with parallel_env(), or module:function"
    )
    source.add_argument("--from-spec", metavar="FILE", help="copy an existing env spec file")
    parser.add_argument(
        "--kwargs", default="{}", help="JSON object of environment arguments, e.g. '{\"a\": 1}'"
    )
    parser.add_argument(
        "--wrapper",
        action="append",
        default=[],
        metavar="NAME[:JSON]",
        help="wrapper, in order; repeatable; e.g. more_sensor or 'vec_to_pixel:{\"grey\": true}'",
    )
    parser.add_argument(
        "--copies", type=int, default=1, help="environment copies per build (default 1)"
    )
    parser.add_argument(
        "--behaviors",
        "--behaviours",
        dest="behaviors",
        default=None,
        metavar="JSON",
        help="pettingzoo: JSON object behaviour name -> agents (default: grouped by spaces "
        "and name prefix)",
    )
    parser.add_argument(
        "--teams",
        default=None,
        metavar="JSON",
        help="pettingzoo: JSON object team name -> agents (default: one team per behaviour; "
        "'{}': no teams)",
    )
    parser.add_argument(
        "--dir", type=Path, default=Path("envs"), help="output folder (default: envs)"
    )
    parser.add_argument("--comment", default="", help="text for the spec file's header comment")
    parser.add_argument("--force", action="store_true", help="replace existing files")
    parser.add_argument(
        "--no-check", action="store_true", help="write without building the environment once"
    )
    return parser


def _spec_from_options(options: argparse.Namespace) -> EnvSpec:
    if options.from_spec:
        return load_spec(options.from_spec)
    kind = "pettingzoo" if options.pettingzoo else "gymnasium"
    wrappers = [parse_wrapper(w).to_value() for w in options.wrapper]
    data = {
        "kind": kind,
        "id": options.pettingzoo or options.gym_id,
        "kwargs": _json_object("--kwargs", options.kwargs),
        "wrappers": wrappers,
        "copies": options.copies,
    }
    for key in ("behaviors", "teams"):
        value = getattr(options, key)
        if value is not None:
            data[key] = _json_object(f"--{key}", value)
    return EnvSpec.from_dict(data, source="command line")


def main(argv: Sequence[str] | None = None) -> int:
    """Runs the command.

    Args:
        argv: Arguments without the program name (default: sys.argv[1:]).

    Returns:
        0 on success, 2 when the spec is refused.
    """
    from mlagents_modelreg.envs.describe import describe_env

    options = build_parser().parse_args(argv)
    try:
        spec = _spec_from_options(options)
        if not options.no_check:
            env = make_vector_env(spec, copies=1, behavior=options.name)
            print(f"{options.name}: {describe_env(options.name, env)}")
            env.close()
        launcher, spec_file = write_launcher(
            options.name, spec, options.dir, comment=options.comment, force=options.force
        )
    except (ValueError, EnvSpecError, HostError, FileExistsError, OSError) as error:
        print(f"make_launcher: {error}", file=sys.stderr)
        return 2
    print(f"wrote {launcher} and {spec_file}; train with --env={launcher}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
