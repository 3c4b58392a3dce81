"""Prints what the trainer sees of every launcher in envs/: observation and action shapes.

``python -m mlagents_modelreg.launchers.describe [NAME ...] [--dir envs] [--via-host]``

Shapes are the trainer's: a visual observation is channels first, (C, H, W). A launcher that
serves several behaviours (a PettingZoo env whose agents form groups) gets one line per
behaviour, each starting with the behaviour's name. By default each environment is built in
this process from the launcher's ``NAME.env.yaml`` and mapped onto behaviours as the host maps
it (:func:`mlagents_modelreg.host.mapping.serve_as_behaviors`); a launcher without a spec, or
every launcher with ``--via-host``, is started as mlagents-learn would start it and asked
through ML-Agents' UnityEnvironment.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

from mlagents_modelreg.host.errors import HostError
from mlagents_modelreg.host.mapping import serve_as_behaviors
from mlagents_modelreg.host.spaces import BehaviorAdapter
from mlagents_modelreg.launchers.factory import make_vector_env
from mlagents_modelreg.launchers.spec import load_spec, spec_path_for
from mlagents_modelreg.launchers.via_host import started_via_host


def _format(
    observations: Sequence[tuple[tuple[int, ...], bool]],
    continuous: int,
    branches: Sequence[int],
    agents: int,
) -> str:
    shown = ", ".join(f"{shape}{' visual' if visual else ''}" for shape, visual in observations)
    actions = f"{continuous} continuous" if continuous else f"discrete branches {tuple(branches)}"
    return f"observations [{shown}]; actions {actions}; {agents} agent(s) per build"


def _describe_adapter(adapter: BehaviorAdapter, agents: int) -> str:
    observations = [(o.header.shape, o.visual) for o in adapter.observations]
    actions = adapter.actions
    return _format(observations, actions.continuous_size, actions.discrete_branches, agents)


def describe_env(name: str, env: object) -> str:
    """The observation and action shapes of an env as the host serves it.

    Args:
        name: The launcher's (a VectorEnv's behaviour) name.
        env: A VectorEnv or a MultiBehaviorEnv; it is reset once, to count its agents.

    Returns:
        One line for a single behaviour; for several behaviours one line each, starting with
        ``behaviour NAME:``.

    Raises:
        HostError: The host cannot serve the env (which is then closed).
    """
    served = serve_as_behaviors(name, env)
    reports = served.env.reset(seed=0)
    lines = []
    for adapter in served.adapters:
        report = reports.get(adapter.behavior)
        agents = 0 if report is None else len(report.agent_ids)
        line = _describe_adapter(adapter, agents)
        lines.append(line if len(served.adapters) == 1 else f"behaviour {adapter.behavior}: {line}")
    return "\n".join(lines)


def _describe_via_host(launcher: Path) -> str:
    from mlagents_envs.base_env import DimensionProperty

    translational = DimensionProperty.TRANSLATIONAL_EQUIVARIANCE
    with tempfile.TemporaryDirectory() as logs, started_via_host(launcher, logs) as env:
        env.reset()
        specs = dict(env.behavior_specs)
        steps = {behavior: env.get_steps(behavior) for behavior in specs}
    lines = []
    for behavior, spec in specs.items():
        observations = [
            (tuple(o.shape), translational in o.dimension_property) for o in spec.observation_specs
        ]
        action = spec.action_spec
        decisions, terminals = steps[behavior]
        agents = len(decisions) + len(terminals)
        line = _format(observations, action.continuous_size, action.discrete_branches, agents)
        lines.append(line if len(specs) == 1 else f"behaviour {behavior.split('?')[0]}: {line}")
    return "\n".join(lines)


def describe_launcher(launcher: Path, *, via_host: bool = False) -> str:
    """One line about a launcher: what it serves and the shapes the trainer sees.

    Args:
        launcher: An executable in envs/.
        via_host: Start it through UnityEnvironment even when it can be built in-process.

    Returns:
        The description.

    Raises:
        EnvSpecError: Its spec is invalid.
        HostError: The environment cannot be built or served.
        mlagents_envs.exception.UnityException: Starting it through UnityEnvironment failed.
    """
    spec_file = spec_path_for(launcher)
    if via_host or not spec_file.exists():
        return _describe_via_host(launcher)
    spec = load_spec(spec_file)
    env = make_vector_env(spec, copies=spec.per_build, behavior=launcher.name, seed=0)
    try:
        first, newline, more = describe_env(launcher.name, env).partition("\n")
        return f"{first} ({spec.summary()}){newline}{more}"
    finally:
        env.close()


def launchers(directory: Path) -> list[Path]:
    """The executable launchers of a folder, by name."""
    return sorted(
        p
        for p in directory.iterdir()
        if p.is_file() and os.access(p, os.X_OK) and "." not in p.name
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Prints one line per launcher.

    Args:
        argv: Arguments without the program name (default: sys.argv[1:]).

    Returns:
        0 when every launcher could be described, 1 otherwise.
    """
    parser = argparse.ArgumentParser(
        prog="python -m mlagents_modelreg.launchers.describe", description=__doc__.splitlines()[0]
    )
    parser.add_argument("names", nargs="*", help="launchers to describe (default: all)")
    parser.add_argument("--dir", type=Path, default=Path("envs"), help="launcher folder")
    parser.add_argument("--via-host", action="store_true", help="ask each through the host")
    options = parser.parse_args(argv)
    paths = [options.dir / n for n in options.names] if options.names else launchers(options.dir)
    failed = False
    width = max((len(p.name) for p in paths), default=0)
    for path in paths:
        try:
            line = describe_launcher(path, via_host=options.via_host)
        except Exception as error:  # one broken launcher must not hide the others
            failed = True
            message = str(error) if isinstance(error, HostError) else repr(error)
            line = f"ERROR {message}"
        first, *more = line.splitlines() or [""]
        print(f"{path.name:<{width}}  {first}", flush=True)
        for other in more:
            print(f"{'':<{width}}  {other}", flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
