"""``python -m mlagents_modelreg.host ENV_NAME --factory pkg.mod:fn [unity-style args...]``."""

import os
import sys

# Read before the slow imports: a parent that dies meanwhile would go unnoticed.
_PARENT_PID = os.getppid()

from mlagents_modelreg.host.cli import main  # noqa: E402

sys.exit(main(parent_pid=_PARENT_PID))
