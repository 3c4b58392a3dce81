"""Command line of the host, as a Unity player build accepts it.

``python -m mlagents_modelreg.host ENV_NAME --factory pkg.mod:fn [--areas-per-build N]
[--mlagents-port N] [-logFile F] [-nographics] [-batchmode] [--timeout S]``; any other argument
(Unity's own flags, ``--env-args`` meant for a real build) is logged and ignored. The factory
builds the env (see :mod:`mlagents_modelreg.host.env_factory`).
"""

from __future__ import annotations

import argparse
import functools
import logging
import os
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path

from mlagents_modelreg.host import env_factory
from mlagents_modelreg.host.serve import EXIT_ERROR, EXIT_TRAINER_LOST, serve

DEFAULT_PORT = 5004  # Unity's default communicator port
logger = logging.getLogger("mlagents_modelreg.host")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (unknown arguments are left to the caller)."""
    parser = argparse.ArgumentParser(
        prog="python -m mlagents_modelreg.host",
        description="Serve a gymnasium vector env or a multi-behaviour env to mlagents-learn as if "
        "it were a Unity build.",
        allow_abbrev=False,
    )
    parser.add_argument("env_name", help="launcher name, also the behaviour name")
    parser.add_argument("--mlagents-port", type=int, default=DEFAULT_PORT, dest="port")
    parser.add_argument("-logFile", "-logfile", dest="log_file", default=None)
    parser.add_argument("-nographics", action="store_true", help="accepted and ignored")
    parser.add_argument("-batchmode", action="store_true", help="accepted and ignored")
    parser.add_argument(
        "--factory",
        default=None,
        help="serve the env of this 'package.module:function' factory under ENV_NAME (required)",
    )
    parser.add_argument(
        "--areas-per-build",
        type=int,
        default=1,
        help="agent areas of one build for --factory; multiplied by the trainer's num_areas",
    )
    parser.add_argument(
        "--timeout",
        type=float,
        default=300.0,
        help="seconds to wait for the trainer's first reply before exiting (default 300); "
        "once connected the host waits as long as the trainer takes, as a Unity build does",
    )
    parser.add_argument("--log-level", default="INFO", choices=["DEBUG", "INFO", "WARNING"])
    return parser


def configure_logging(log_file: str | None, level: str) -> None:
    """Logs to stderr and, unless it is None or "-", appends to log_file (parents created).

    Appending keeps the log of an earlier host when mlagents-learn restarts a crashed worker.

    Args:
        log_file: The ``-logFile`` argument.
        level: Logging level name.
    """
    formatter = logging.Formatter("%(asctime)s %(levelname)s [mlagents_modelreg.host] %(message)s")
    handlers: list[logging.Handler] = [logging.StreamHandler(sys.stderr)]
    if log_file and log_file != "-":
        Path(log_file).parent.mkdir(parents=True, exist_ok=True)
        handlers.append(logging.FileHandler(log_file, mode="a", encoding="utf-8"))
    # Python's warnings (a deprecated spec key, say) go to the log too: under mlagents-learn
    # the host's stderr is /dev/null, so a warning printed there would reach no one.
    logging.captureWarnings(True)
    warnings_logger = logging.getLogger("py.warnings")
    for handler in handlers:
        handler.setFormatter(formatter)
        logger.addHandler(handler)
        warnings_logger.addHandler(handler)
    warnings_logger.propagate = False
    console = _trainer_console_handler(log_file)
    if console is not None:
        logger.addHandler(console)
    logger.setLevel(level)
    logger.propagate = False


class _OneLineFormatter(logging.Formatter):
    def __init__(self, log_file: str | None) -> None:
        super().__init__()
        self.details = f" (details: {log_file})" if log_file and log_file != "-" else ""

    def format(self, record: logging.LogRecord) -> str:
        return f"[mlagents_modelreg.host] ERROR: {record.getMessage()}{self.details}"


def _is_devnull(path: str) -> bool:
    try:
        return os.path.samefile(path, os.devnull)
    except OSError:
        return False


def _trainer_console_handler(log_file: str | None) -> logging.Handler | None:
    """A handler that shows the host's errors on the console of mlagents-learn.

    mlagents-learn starts a build with stdout and stderr sent to /dev/null (unless --debug), so
    a message the host writes to its own stderr never reaches the user, who would only see
    "Environment shut down with return code 1". The trainer worker that started the host still
    has the user's console as its stderr; errors (one line each) are written there too.
    """
    if not _is_devnull("/proc/self/fd/2"):
        return None
    trainer_stderr = f"/proc/{os.getppid()}/fd/2"
    if not os.path.exists(trainer_stderr) or _is_devnull(trainer_stderr):
        return None
    try:
        stream = open(trainer_stderr, "a", encoding="utf-8")  # noqa: SIM115 - lives with the process
    except OSError:
        return None
    handler = logging.StreamHandler(stream)
    handler.setLevel(logging.ERROR)
    handler.setFormatter(_OneLineFormatter(log_file))
    return handler


def watch_parent(parent: int, poll_s: float = 1.0) -> None:
    """Exits the process when its parent (the trainer's worker) dies.

    Args:
        parent: Process id of the parent to watch.
        poll_s: Seconds between checks.
    """

    def watch() -> None:
        while True:
            time.sleep(poll_s)
            if os.getppid() != parent:
                logger.error("the trainer process %d is gone; exiting", parent)
                for handler in logger.handlers:
                    handler.flush()
                os._exit(EXIT_TRAINER_LOST)

    threading.Thread(target=watch, name="parent-watchdog", daemon=True).start()


def main(argv: Sequence[str] | None = None, *, parent_pid: int | None = None) -> int:
    """Runs the host.

    Args:
        argv: Arguments without the program name (default: sys.argv[1:]).
        parent_pid: Parent to watch (default: the current parent); the host exits when it dies.

    Returns:
        The exit code.
    """
    options, unknown = build_parser().parse_known_args(argv)
    configure_logging(options.log_file, options.log_level)
    if unknown:
        logger.info("ignoring arguments %s", unknown)
    parent = os.getppid() if parent_pid is None else parent_pid
    if parent != 1:
        watch_parent(parent)
    make = functools.partial(_make_env, options.factory, options.env_name, options.areas_per_build)
    try:
        return serve(
            options.env_name,
            make,
            port=options.port,
            timeout_s=options.timeout,
            log_path=options.log_file or "",
        )
    except Exception:
        logger.exception("behaviour %r: the host failed", options.env_name)
        return EXIT_ERROR
    finally:
        logging.shutdown()


def _make_env(
    factory: str | None, name: str, areas_per_build: int, num_areas: int, seed: int
) -> object:
    return env_factory.make_env(
        factory, name, num_areas=num_areas, seed=seed, areas_per_build=areas_per_build
    )
