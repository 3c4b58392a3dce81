"""What mlagents-learn leaves in a run folder: the final step and the checkpoints saved.

No ML-Agents import: the grid, its status and the kept copies read these files by name.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Optional

#: ML-Agents' record of each behaviour's checkpoints, written when mlagents-learn exits.
TRAINING_STATUS = Path("run_logs") / "training_status.json"


def final_step(run_dir: Path, behavior: str) -> Optional[int]:
    """The step a run's behaviour ended at, as recorded at exit (None: not recorded).

    mlagents-learn writes the status when it exits, also when interrupted (Ctrl-C, SIGTERM);
    after a kill there is none, or an older one.
    """
    try:
        status = json.loads((run_dir / TRAINING_STATUS).read_text())
        return int(status[behavior]["final_checkpoint"]["steps"])
    except (OSError, ValueError, KeyError, TypeError):
        return None


def checkpoint_step(run_dir: Path, behavior: str) -> Optional[int]:
    """The step of the newest `<behaviour>-<step>.pt` a run saved (None: none saved).

    ML-Agents writes one at every `checkpoint_interval` and at the end of a run, interrupted
    or not, and copies it to `checkpoint.pt`, which a resumed run loads.
    """
    pattern = re.compile(rf"{re.escape(behavior)}-(\d+)\.pt")
    steps = [
        int(match.group(1))
        for path in (run_dir / behavior).glob(f"{behavior}-*.pt")
        if (match := pattern.fullmatch(path.name))
    ]
    return max(steps, default=None)
