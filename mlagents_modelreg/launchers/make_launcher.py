"""Writes a launcher that mlagents-learn's ``--env=`` can start, for any environment.

``python -m mlagents_modelreg.launchers.make_launcher NAME --gym-id ID [options]`` writes two
files: ``envs/NAME``, an executable POSIX sh script that starts the environment host as a
Unity build would be started, and ``envs/NAME.env.yaml``, the env spec it serves (see
:mod:`mlagents_modelreg.launchers.spec`). NAME is also the behaviour name in trainer configs.

Examples::

    python -m mlagents_modelreg.launchers.make_launcher HalfCheetahMoreSensor \\
        --gym-id HalfCheetah-v5 --wrapper more_sensor
    python -m mlagents_modelreg.launchers.make_launcher CartPolePixels --gym-id CartPole-v1 \\
        --wrapper 'vec_to_pixel:{"crop": [160, 0, 160, 360], "center_on": "cartpole",
                                 "resize": [40, 90], "difference": true}'
    python -m mlagents_modelreg.launchers.make_launcher Pursuit \\
        --pettingzoo pettingzoo.sisl.pursuit_v5 --kwargs '{"max_cycles": 500}'
    python -m mlagents_modelreg.launchers.make_launcher KnightsArchersZombies \\
        --pettingzoo pettingzoo.butterfly.knights_archers_zombies_v11 \\
        --behaviors '{"Archer": ["archer_0", "archer_1"], "Knight": ["knight_0", "knight_1"]}'
    python -m mlagents_modelreg.launchers.make_launcher 3DBall \\
        --factory mlagents_modelreg.envs.ball3d:make_ball3d --areas-per-build 12
    python -m mlagents_modelreg.launchers.make_launcher --rewrite   # every spec in envs/

By default the environment is built once first, so a spec that cannot launch is refused
before anything is written; the observation and action shapes are printed. ``--rewrite``
writes existing launchers again from their specs with the current templates, keeping each
spec's descriptive comment (the comment lines above its generated header).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import stat
import sys
import textwrap
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml

from mlagents_modelreg.host.errors import HostError
from mlagents_modelreg.launchers.describe import describe_env, launchers
from mlagents_modelreg.launchers.factory import make_vector_env
from mlagents_modelreg.launchers.spec import (
    KIND_KEYS,
    SPEC_ENV_VAR,
    SPEC_SUFFIX,
    EnvSpec,
    EnvSpecError,
    WrapperSpec,
    load_spec,
    spec_path_for,
)
from mlagents_modelreg.paths import REPO_ROOT

_NAME = re.compile(r"[A-Za-z0-9_-]+")
FACTORY = "mlagents_modelreg.launchers.factory:make_from_spec"
"""The host factory every launcher names."""
_PROGRAM = "python -m mlagents_modelreg.launchers.make_launcher"

_LAUNCHER = """\
#!/bin/sh
# mlagents-learn runs this file as if it were a Unity build: --env={env_arg}.
# It serves the environment that {spec_name} beside it describes.
# Written by `{program}`: edit the spec, not this file.
# Python: $MLAGENTS_MODELREG_PYTHON (set by the trainer plugin), else the repository's .venv,
# else python3. The repository root goes first on PYTHONPATH so an uninstalled checkout works
# too, and the working directory last (modules of one's own env stay importable), never before
# the root: `python -m` would put it first, and a directory holding another copy of
# mlagents_modelreg would serve that copy, so the host runs through runpy with the working
# directory's entry taken off the front of sys.path.
here=$(CDPATH= cd -- "$(dirname -- "$0")" && pwd)
root=$(CDPATH= cd -- "$here/{root}" && pwd)
if [ -n "${{MLAGENTS_MODELREG_PYTHON:-}}" ]; then
    python=$MLAGENTS_MODELREG_PYTHON
elif [ -x "$root/.venv/bin/python" ]; then
    python=$root/.venv/bin/python
else
    python=python3
fi
PYTHONPATH="$root${{PYTHONPATH:+:$PYTHONPATH}}:$PWD"
{spec_var}="$here/{spec_name}"
export PYTHONPATH {spec_var}
exec "$python" -c '{host_runner}' {name} --factory {factory} "$@"
"""

HOST_RUNNER = (
    'import runpy, sys; sys.path = [p for p in sys.path if p != ""]; '
    'runpy.run_module("mlagents_modelreg.host", run_name="__main__", alter_sys=True)'
)
"""`python -c` code of every launcher: `python -m mlagents_modelreg.host` without the working
directory at the front of sys.path (Python 3.10 has no PYTHONSAFEPATH)."""

HEADER_START = "# Env spec of the launcher "
"""The first line of a spec file's generated header; the comment lines above it are kept."""
_KIND_NOTES = {
    "pettingzoo": (
        " and mlagents_modelreg/launchers/pettingzoo_groups.py",
        ", or one per group of agents",
    ),
}
"""Per kind: more modules to read, and more about the behaviour names."""


def launcher_text(name: str, directory: Path) -> str:
    """The sh launcher of ``directory/name``; what it serves is in ``name.env.yaml`` beside it.

    Args:
        name: Launcher and behaviour name.
        directory: Where it will be written; the checkout's root is found relative to it.

    Returns:
        The script.
    """
    root = os.path.relpath(REPO_ROOT, directory.resolve())
    env_arg = os.path.relpath(directory.resolve() / name, REPO_ROOT)
    return _LAUNCHER.format(
        env_arg=env_arg if not env_arg.startswith("..") else name,
        spec_name=name + SPEC_SUFFIX,
        program=_PROGRAM,
        root=root,
        spec_var=SPEC_ENV_VAR,
        name=name,
        factory=FACTORY,
        host_runner=HOST_RUNNER,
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
    lines = [line.rstrip() for line in comment.strip("\n").splitlines()]
    comment_block = "".join(f"# {line}\n" if line.strip() else "#\n" for line in lines)
    modules, names = _KIND_NOTES.get(spec.kind, ("", ""))
    about = (
        f"{HEADER_START[2:]}{name} beside this file. Keys of kind {spec.kind}: "
        f"{', '.join(KIND_KEYS[spec.kind])}; see mlagents_modelreg/launchers/spec.py{modules}. "
        f"Behaviour name: {name!r}{names}."
    )
    lines = textwrap.wrap(about, width=98, break_long_words=False, break_on_hyphens=False)
    lines.append(f"What the trainer sees: `python -m mlagents_modelreg.launchers.describe {name}`.")
    header = (comment_block + "#\n" if comment_block else "") + "".join(
        f"# {line}\n" for line in lines
    )
    return header + yaml.safe_dump(spec.to_dict(), sort_keys=False, default_flow_style=None)


def spec_comment(text: str) -> str:
    """The descriptive comment of a spec file: its first comment lines, above the header.

    Args:
        text: The spec file's text.

    Returns:
        The comment without ``#`` markers, as :func:`spec_text` takes it ("" if none).
    """
    lines: list[str] = []
    for line in text.splitlines():
        if not line.startswith("#") or line.startswith(HEADER_START):
            break
        lines.append(line[2:] if line.startswith("# ") else line[1:])
    while lines and not lines[-1].strip():
        lines.pop()
    return "\n".join(lines)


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
    launcher, spec_file = directory / name, spec_path_for(directory / name)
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
        prog=_PROGRAM,
        description="Write envs/NAME and envs/NAME.env.yaml, serving a gymnasium or "
        "PettingZoo environment or a factory's env to mlagents-learn --env=envs/NAME; or "
        "rewrite existing launchers from their specs (--rewrite).",
        allow_abbrev=False,
    )
    parser.add_argument(
        "name", nargs="?", help="launcher name, also the behaviour name (--rewrite: optional)"
    )
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--gym-id", help="gymnasium id, e.g. HalfCheetah-v5")
    source.add_argument(
        "--pettingzoo", metavar="MODULE", help="module with parallel_env(), or module:function"
    )
    source.add_argument(
        "--factory",
        metavar="FUNCTION",
        help="'package.module:function' called as function(NAME, num_areas=..., seed=..., "
        "**kwargs), returning a VectorEnv or a MultiBehaviorEnv",
    )
    source.add_argument("--from-spec", metavar="FILE", help="copy an existing env spec file")
    source.add_argument(
        "--rewrite",
        action="store_true",
        help="write NAME (default: every launcher with a spec in --dir) again from its spec "
        "with the current templates, keeping the spec's comment",
    )
    parser.add_argument(
        "--kwargs", default=None, help="JSON object of environment arguments, e.g. '{\"a\": 1}'"
    )
    parser.add_argument(
        "--wrapper",
        action="append",
        default=[],
        metavar="NAME[:JSON]",
        help="gymnasium: wrapper, in order; repeatable; e.g. more_sensor or "
        "'vec_to_pixel:{\"grey\": true}'",
    )
    parser.add_argument(
        "--copies",
        type=int,
        default=None,
        help="gymnasium, pettingzoo: environment copies per build (default 1)",
    )
    parser.add_argument(
        "--areas-per-build",
        type=int,
        default=None,
        help="factory: agent areas of one build, multiplied by --num-areas (default 1)",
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
    parser.add_argument(
        "--comment",
        default=None,
        help="text for the spec file's header comment (default with --from-spec and "
        "--rewrite: the spec's own)",
    )
    parser.add_argument("--force", action="store_true", help="replace existing files")
    parser.add_argument(
        "--no-check", action="store_true", help="write without building the environment once"
    )
    return parser


def _spec_from_options(options: argparse.Namespace) -> EnvSpec:
    if options.from_spec:
        return load_spec(options.from_spec)
    if options.pettingzoo:
        data: dict[str, Any] = {"kind": "pettingzoo", "id": options.pettingzoo}
    elif options.factory:
        data = {"kind": "factory", "factory": options.factory}
    else:
        data = {"kind": "gymnasium", "id": options.gym_id}
    if options.kwargs is not None:
        data["kwargs"] = _json_object("--kwargs", options.kwargs)
    if options.wrapper:
        data["wrappers"] = [parse_wrapper(w).to_value() for w in options.wrapper]
    for key in ("copies", "areas_per_build"):
        if getattr(options, key) is not None:
            data[key] = getattr(options, key)
    for key in ("behaviors", "teams"):
        value = getattr(options, key)
        if value is not None:
            data[key] = _json_object(f"--{key}", value)
    return EnvSpec.from_dict(data, source="command line")


def _check(name: str, spec: EnvSpec) -> None:
    """Builds the env once and prints its shapes.

    Raises:
        HostError: It cannot be built or served.
    """
    env = make_vector_env(spec, copies=spec.per_build, behavior=name, seed=0)
    try:
        print(f"{name}: {describe_env(name, env)}", flush=True)
    finally:
        env.close()


def _write_one(options: argparse.Namespace) -> None:
    if options.name is None:
        raise ValueError("launcher name: expected a NAME, got none")
    spec = _spec_from_options(options)
    comment = options.comment
    if comment is None:
        comment = spec_comment(Path(options.from_spec).read_text()) if options.from_spec else ""
    if not options.no_check:
        _check(options.name, spec)
    launcher, spec_file = write_launcher(
        options.name, spec, options.dir, comment=comment, force=options.force
    )
    print(f"wrote {launcher} and {spec_file}; train with --env={launcher}")


def _rewrite(options: argparse.Namespace) -> None:
    if options.name is None and options.comment is not None:
        raise ValueError("--comment: expected a NAME with --rewrite, got none")
    if options.name is not None:
        names = [options.name]
    else:
        names = [p.name for p in launchers(options.dir) if spec_path_for(p).exists()]
        for path in launchers(options.dir):
            if not spec_path_for(path).exists():
                print(f"left alone: {path} (no {path.name}{SPEC_SUFFIX} beside it)")
    for name in names:
        spec_file = spec_path_for(options.dir / name)
        spec = load_spec(spec_file)
        comment = options.comment
        if comment is None:
            comment = spec_comment(spec_file.read_text(encoding="utf-8"))
        if not options.no_check:
            _check(name, spec)
        write_launcher(name, spec, options.dir, comment=comment, force=True)
        print(f"rewrote {options.dir / name} and {spec_file}", flush=True)


def main(argv: Sequence[str] | None = None) -> int:
    """Runs the command.

    Args:
        argv: Arguments without the program name (default: sys.argv[1:]).

    Returns:
        0 on success, 2 when the spec is refused.
    """
    arguments = list(sys.argv[1:] if argv is None else argv)
    if any(a == "--behaviours" or a.startswith("--behaviours=") for a in arguments):
        warnings.warn(
            "--behaviours is deprecated; use --behaviors (as ML-Agents spells it)",
            FutureWarning,
            stacklevel=2,
        )
    options = build_parser().parse_args(arguments)
    try:
        if options.rewrite:
            _rewrite(options)
        else:
            _write_one(options)
    except (ValueError, EnvSpecError, HostError, FileExistsError, OSError) as error:
        print(f"make_launcher: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
