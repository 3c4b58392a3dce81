"""A daemon thread releases free heap pages; large blocks are no longer mmapped each time.

The release's effect on a run's memory and the old fixed threshold's cost per update are
measured by benchmarks/replay_memory.py and benchmarks/allocator.py (see
benchmarks/RESULTS.md), not here: they depend on the allocation history of a whole run.
"""

from __future__ import annotations

import resource
import subprocess
import sys
import textwrap

import pytest

from mlagents_modelreg.runtime.allocator import (
    DEFAULT_RELEASE_INTERVAL_S,
    RELEASE_INTERVAL_VARIABLE,
    release_interval_s,
    start_releasing_free_memory,
)

linux_only = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's malloc")


def test_the_interval_defaults_to_5_s_and_0_turns_it_off() -> None:
    assert release_interval_s({}) == DEFAULT_RELEASE_INTERVAL_S == 5.0
    assert release_interval_s({RELEASE_INTERVAL_VARIABLE: ""}) == 5.0
    assert release_interval_s({RELEASE_INTERVAL_VARIABLE: "2.5"}) == 2.5
    assert release_interval_s({RELEASE_INTERVAL_VARIABLE: "0"}) == 0.0


EXPECTED = "expected 0 (no release) or a number of seconds >= 0.1"


@pytest.mark.parametrize("text", ["soon", "-1", "inf", "nan", "0.01"])
def test_a_bad_interval_names_the_variable(text: str) -> None:
    with pytest.raises(ValueError) as error:
        release_interval_s({RELEASE_INTERVAL_VARIABLE: text})
    message = str(error.value)
    assert message.startswith(f"{RELEASE_INTERVAL_VARIABLE}: {EXPECTED}, got {text!r}")


@pytest.mark.parametrize("value", [-1.0, 0.001, float("nan"), float("inf")])
def test_a_bad_interval_given_in_code_is_an_error(value: float) -> None:
    with pytest.raises(ValueError, match="interval_s: expected 0"):
        start_releasing_free_memory(value)


def _run(code: str, **environment: str) -> str:
    """Runs ``code`` in a fresh interpreter (malloc's state is per process); its stdout."""
    import os

    env = {k: v for k, v in os.environ.items() if not k.startswith("MALLOC_")}
    env.pop(RELEASE_INTERVAL_VARIABLE, None)
    env.update(environment)
    result = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    return result.stdout + result.stderr


# Reallocating a 1.5 MiB block 50 times after the plugin registered: page faults per
# allocation. With the old fixed 128 KiB mmap threshold each one is a fresh mapping (one fault
# per page); glibc's own threshold rises past the block after its first free, so the heap
# reuses it. Under 2 MiB, so that no transparent huge page fits in and changes the count.
FAULTS_PER_LARGE_ALLOCATION = """
    import resource, threading
    import numpy as np
    from mlagents.plugins.trainer_type import register_trainer_plugins
    register_trainer_plugins()
    def block():
        a = np.ones(3 * 2**19, dtype=np.uint8)
        return int(a[-1])
    for _ in range(5):
        block()
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(50):
        block()
    faults = (resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before) / 50
    names = [t.name for t in threading.enumerate()]
    print("faults", faults)
    print("releasing", "mlagents-modelreg-release-memory" in names)
"""


def _faults(output: str) -> float:
    return float(output.split("faults ")[1].split()[0])


@linux_only
def test_after_the_plugin_a_large_block_is_reused_not_mapped_afresh() -> None:
    output = _run(FAULTS_PER_LARGE_ALLOCATION)
    assert "releasing True" in output, output
    # The old fixed threshold, which a user can still ask for, as the measurement's control.
    fixed = _run(FAULTS_PER_LARGE_ALLOCATION, MALLOC_MMAP_THRESHOLD_="131072")
    pages = 3 * 2**19 / resource.getpagesize()
    assert _faults(fixed) > pages / 2, fixed
    assert _faults(output) < pages / 20, output


@linux_only
def test_0_starts_no_thread_and_a_bad_value_is_logged_not_fatal() -> None:
    output = _run(FAULTS_PER_LARGE_ALLOCATION, **{RELEASE_INTERVAL_VARIABLE: "0"})
    assert "releasing False" in output, output
    output = _run(FAULTS_PER_LARGE_ALLOCATION, **{RELEASE_INTERVAL_VARIABLE: "soon"})
    assert "releasing False" in output, output
    assert f"{RELEASE_INTERVAL_VARIABLE}: {EXPECTED}, got 'soon'" in output, output


@linux_only
def test_the_thread_releases_free_pages() -> None:
    """A freed 64 MiB heap region leaves the resident set within a few release intervals."""
    output = _run(
        """
        import resource, time
        import numpy as np
        from mlagents_modelreg.runtime.allocator import releases_so_far, start_releasing_free_memory
        def rss():
            with open("/proc/self/statm") as f:
                return int(f.read().split()[1]) * resource.getpagesize()
        # One 1 MiB block freed raises glibc's mmap threshold past it; then 64 such blocks come
        # from the heap, and a live block on top of them keeps the heap from shrinking at its
        # end: only malloc_trim gives their pages back.
        warm = np.ones(2**20, dtype=np.uint8)
        del warm
        blocks = [np.ones(2**20, dtype=np.uint8) for _ in range(64)]
        top = np.ones(2**16, dtype=np.uint8)
        full = rss()
        del blocks
        time.sleep(0.2)
        kept = rss()
        assert start_releasing_free_memory(0.2)
        time.sleep(1.0)
        print("held_mib", (kept - full + 64 * 2**20) / 2**20, "freed_mib", (kept - rss()) / 2**20)
        print("releases", releases_so_far())
        """
    )
    held = float(output.split("held_mib ")[1].split()[0])
    freed = float(output.split("freed_mib ")[1].split()[0])
    assert held > 48, output  # free() alone kept the pages
    assert freed > 48, output
    assert int(output.split("releases ")[1].split()[0]) >= 1, output
