"""Every script and benchmark starts: its imports resolve and its --help prints."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

#: Runs mlagents-learn or other processes end to end: minutes, not seconds (`make test-unit`
#: leaves them out; `make test` and CI run them).
pytestmark = pytest.mark.e2e

REPO = Path(__file__).resolve().parents[2]
#: scripts/, benchmarks/ and the one-off scripts kept beside their results in docs/results/.
TOOLS = (
    sorted((REPO / "scripts").glob("*.py"))
    + sorted(p for p in (REPO / "benchmarks").glob("*.py") if p.name != "common.py")
    + sorted((REPO / "docs" / "results").glob("*/*.py"))
)


@pytest.mark.parametrize("tool", TOOLS, ids=lambda p: str(p.relative_to(REPO)))
def test_the_tool_starts(tool: Path) -> None:
    completed = subprocess.run(
        [sys.executable, str(tool), "--help"], capture_output=True, text=True, timeout=120
    )
    assert completed.returncode == 0, completed.stderr[-2000:]
    assert "usage:" in completed.stdout
