"""A launcher started as mlagents-learn starts it, through ML-Agents' UnityEnvironment."""

from __future__ import annotations

import socket
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any


def free_port() -> int:
    """A TCP port on localhost that nothing listens on now."""
    with socket.socket() as sock:
        sock.bind(("localhost", 0))
        return sock.getsockname()[1]


@contextmanager
def started_via_host(launcher: Path, log_folder: str, **kwargs: Any) -> Iterator[Any]:
    """Starts a launcher as mlagents-learn would and yields ML-Agents' UnityEnvironment.

    Args:
        launcher: The executable.
        log_folder: Where the host writes ``Player-0.log``.
        **kwargs: More UnityEnvironment arguments (num_areas, seed, timeout_wait, ...).

    Yields:
        The connected ``mlagents_envs.environment.UnityEnvironment``; closed afterwards.
    """
    from mlagents_envs.environment import UnityEnvironment

    # UnityEnvironment notices a build that exited only every timeout_wait / 10 seconds.
    kwargs.setdefault("timeout_wait", 60)
    env = UnityEnvironment(
        file_name=str(launcher),
        base_port=free_port(),
        no_graphics=True,
        log_folder=log_folder,
        **kwargs,
    )
    try:
        yield env
    finally:
        env.close()
