"""Errors of the user's own making end mlagents-learn with their message, not a traceback.

mlagents-learn does not catch TrainerConfigError or UnityTrainerException: Python prints a
32-81 line traceback above the one line that says what is wrong. Installed when the plugin
loads, this hook prints only the message (and that `--debug` shows the traceback) for those
two types, which ML-Agents and this package raise for bad configs, checkpoints and
environments; any other exception is a bug and keeps its traceback. The exit status stays 1.

Three more are the user's too, and end with one line:
- a YAML error in the trainer config: ML-Agents' "Error parsing yaml file" keeps the file,
  line and column of its cause (which the traceback alone showed), and a YAML error ML-Agents
  does not catch (a tab, a bad token) is reported the same way;
- a full disk (or quota) while writing: which file, and that the files saved before are whole
  (checkpoints and the replay buffer are written beside and renamed once whole);
- an environment that does not answer within `--timeout-wait` (UnityTimeOutException, 24
  lines of traceback and a checklist for Unity builds): what to do, and where its log is.
"""

from __future__ import annotations

import errno
import sys
from types import TracebackType
from typing import Optional

import yaml
from mlagents.trainers.exception import TrainerConfigError, UnityTrainerException
from mlagents_envs.exception import UnityTimeOutException

USER_ERRORS = (TrainerConfigError, UnityTrainerException)
_installed = False


_FULL = (errno.ENOSPC, errno.EDQUOT)


def _where_in_yaml(error: yaml.YAMLError) -> str:
    """`FILE:LINE:COLUMN: problem` of a YAML error (its text where it has no mark)."""
    mark = getattr(error, "problem_mark", None)
    problem = getattr(error, "problem", None) or str(error)
    if mark is None:
        return str(error)
    return f"{mark.name}:{mark.line + 1}:{mark.column + 1}: {problem}"


def describe(error: BaseException) -> Optional[str]:
    """The one line a user error ends mlagents-learn with; None for a bug (a traceback)."""
    cause = error.__cause__
    if isinstance(error, TrainerConfigError) and isinstance(cause, yaml.YAMLError):
        return f"{type(error).__name__}: {error} ({_where_in_yaml(cause)})"
    if isinstance(error, USER_ERRORS):
        return f"{type(error).__name__}: {error}"
    if isinstance(error, yaml.YAMLError):
        return f"the trainer config is not valid YAML: {_where_in_yaml(error)}"
    if isinstance(error, UnityTimeOutException):
        return (
            "UnityTimeOutException: the environment took too long to respond (no answer within"
            " --timeout-wait, default 60 s): one that starts or steps slowly needs a larger"
            " --timeout-wait, one that hung or failed says why in its log"
            " (RESULTS/RUN/run_logs/Player-<worker>.log for a launcher"
            " of envs/; a Unity build also needs no user interaction, Behavior Type 'Default'"
            " and --no-graphics on a headless machine)"
        )
    if isinstance(error, OSError) and error.errno in _FULL:
        where = f" while writing {error.filename}" if error.filename else ""
        return (
            f"{error.strerror or error}{where}: this run stopped. Files saved before are whole"
            " (checkpoints and the replay buffer are written beside and renamed once whole), so"
            " nothing trained up to the last checkpoint was lost; free some space and go on"
            " with --resume"
        )
    return None


def _report(
    kind: type[BaseException], error: BaseException, trace: Optional[TracebackType]
) -> None:
    line = describe(error)
    if line is None or "--debug" in sys.argv:
        sys.__excepthook__(kind, error, trace)
        return
    print(
        "\n(no traceback: this is a problem with the config, a checkpoint, the disk or the "
        "environment; mlagents-learn --debug shows one)",
        file=sys.stderr,
    )
    print(line, file=sys.stderr)


def install() -> None:
    """Sets sys.excepthook in this process, once, unless someone else has set one."""
    global _installed
    if _installed or sys.excepthook is not sys.__excepthook__:
        return
    sys.excepthook = _report
    _installed = True
