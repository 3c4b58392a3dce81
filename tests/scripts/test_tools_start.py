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
TOOLS = sorted((REPO / "scripts").glob("*.py")) + sorted(
    p for p in (REPO / "benchmarks").glob("*.py") if p.name != "common.py"
)


@pytest.mark.parametrize("tool", TOOLS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_the_tool_starts(tool: Path) -> None:
    completed = subprocess.run(
        [sys.executable, str(tool), "--help"], capture_output=True, text=True, timeout=120
    )
    assert completed.returncode == 0, completed.stderr[-2000:]
    assert "usage:" in completed.stdout
