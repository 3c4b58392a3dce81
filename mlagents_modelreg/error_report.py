"""Errors of the user's own making end mlagents-learn with their message, not a traceback.

mlagents-learn does not catch TrainerConfigError or UnityTrainerException: Python prints a
32-81 line traceback above the one line that says what is wrong. Installed when the plugin
loads, this hook prints only the message (and that `--debug` shows the traceback) for those
two types, which ML-Agents and this package raise for bad configs, checkpoints and
environments; any other exception is a bug and keeps its traceback. The exit status stays 1.
"""

from __future__ import annotations

import sys
from types import TracebackType
from typing import Optional

from mlagents.trainers.exception import TrainerConfigError, UnityTrainerException

USER_ERRORS = (TrainerConfigError, UnityTrainerException)
_installed = False


def _report(
    kind: type[BaseException], error: BaseException, trace: Optional[TracebackType]
) -> None:
    if not issubclass(kind, USER_ERRORS) or "--debug" in sys.argv:
        sys.__excepthook__(kind, error, trace)
        return
    print(
        "\n(no traceback: this is a problem with the config, a checkpoint or the "
        "environment; mlagents-learn --debug shows one)",
        file=sys.stderr,
    )
    print(f"{kind.__name__}: {error}", file=sys.stderr)


def install() -> None:
    """Sets sys.excepthook in this process, once, unless someone else has set one."""
    global _installed
    if _installed or sys.excepthook is not sys.__excepthook__:
        return
    sys.excepthook = _report
    _installed = True
