"""The paper's observation changes as gymnasium wrappers, and the names env specs use for them.

* ``more_sensor``: :class:`MoreSensor` (append MuJoCo's cinert and cvel);
* ``vec_to_pixel``: :class:`VecToPixel` (rendered frames, cropped, resized, differenced);
* ``broken_sensor``: :class:`BrokenSensor` (drop entries, stack past observations);
* ``stack_frames``: :class:`BrokenSensor` used only to stack (e.g. images along channels).

An env spec may also name any wrapper class by import path, ``"package.module:Class"``.
"""

from __future__ import annotations

from collections.abc import Callable

import gymnasium as gym

from mlagents_modelreg.envs.wrappers.broken_sensor import BrokenSensor
from mlagents_modelreg.envs.wrappers.more_sensor import MoreSensor
from mlagents_modelreg.envs.wrappers.vec_to_pixel import VecToPixel

WRAPPERS: dict[str, Callable[..., gym.Env]] = {
    "more_sensor": MoreSensor,
    "vec_to_pixel": VecToPixel,
    "broken_sensor": BrokenSensor,
    "stack_frames": BrokenSensor,
}
"""Wrapper names usable in env specs; each is called as ``wrapper(env, **kwargs)``."""

RENDERING_WRAPPERS = frozenset({"vec_to_pixel"})
"""Names whose env must be made with ``render_mode="rgb_array"``."""

__all__ = ["RENDERING_WRAPPERS", "WRAPPERS", "BrokenSensor", "MoreSensor", "VecToPixel"]
