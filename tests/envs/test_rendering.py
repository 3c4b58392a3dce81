"""Headless pygame: no display needed, and SIGTERM still stops a process that has rendered."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest

from mlagents_modelreg.envs import rendering

_RENDER_THEN_WAIT = """
import os, time
import gymnasium as gym
from mlagents_modelreg.envs.wrappers.vec_to_pixel import VecToPixel
from mlagents_modelreg.launchers.factory import make_env
from mlagents_modelreg.launchers.spec import load_spec
from mlagents_modelreg.paths import ENV_DIR
os.environ["SDL_VIDEODRIVER"] = "dummy"
if {through_factory}:  # as a launcher builds its env
    env = make_env(load_spec(ENV_DIR / "CartPolePixelsV0.env.yaml"))
    env.reset(seed=0)
else:  # a user's own script: only the wrapper knows it will render
    env = VecToPixel(gym.make("CartPole-v1", render_mode="rgb_array"))
print("rendered", flush=True)
time.sleep(60)
"""


def test_the_users_sdl_settings_are_kept(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("SDL_VIDEODRIVER", "x11")
    monkeypatch.setenv("SDL_NO_SIGNAL_HANDLERS", "0")
    monkeypatch.delenv("SDL_AUDIODRIVER", raising=False)
    rendering.use_headless_pygame()
    assert os.environ["SDL_VIDEODRIVER"] == "x11"
    assert os.environ["SDL_NO_SIGNAL_HANDLERS"] == "0"
    assert os.environ["SDL_AUDIODRIVER"] == "dummy"


@pytest.mark.parametrize("through_factory", [True, False], ids=["launcher-env", "user-script"])
def test_sigterm_stops_a_process_after_pygame_rendered(through_factory: bool) -> None:
    # SDL's default handlers turn SIGTERM into a quit event that a headless env never reads.
    environment = {key: value for key, value in os.environ.items() if not key.startswith("SDL_")}
    process = subprocess.Popen(
        [sys.executable, "-c", _RENDER_THEN_WAIT.format(through_factory=through_factory)],
        env=environment,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    try:
        assert process.stdout is not None
        assert process.stdout.readline().strip() == "rendered"
        process.send_signal(signal.SIGTERM)
        assert process.wait(timeout=20) == -signal.SIGTERM
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
