"""VecToPixel: the paper's "vec-to-pixel" target tasks: the agent sees rendered frames.

Each observation is the env's ``render()`` frame (render_mode "rgb_array"), processed in this
order: crop, resize, grey, difference. The paper's settings (appendix, "Environment Settings
in Vec-to-pixel Tasks"):

* CartPole: the (400, 600) screen cropped around the cart and reduced to (40, 90), as the
  PyTorch DQN tutorial that the paper follows does it: rows 160 to 320, a 360 pixel wide
  window centred on the cart (kept inside the screen), resized by 1/4; the observation is the
  current frame minus the previous one.
  ``VecToPixel(env, crop=(160, 0, 160, 360), center_on="cartpole", resize=(40, 90),
  difference=True)``
* Acrobot: the screen (gymnasium renders 500 x 500; the paper's gym rendered 150 x 150)
  down-sampled to (40, 40), frame difference.
  ``VecToPixel(env, resize=(40, 40), difference=True)``
* dm_control cheetah-run: the (84, 84) frame as it is rendered. ``VecToPixel(env)``

Output: an (H, W, C) Box, C = 3 (colour) or 1 (grey). Frames are uint8 in [0, 255] (the
environment host scales them to [0, 1]); differences are float32 in [-1, 1] (the difference
of the frames scaled to [0, 1]), zero for the first observation of an episode.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from PIL import Image

from mlagents_modelreg.envs.rendering import disable_shadows_and_reflections, keep_signals_from_sdl

#: How `resize` interpolates: "area" averages the pixels each output pixel covers (PIL's
#: BOX; BILINEAR when enlarging); "bicubic" is PIL's antialiased BICUBIC, what torchvision's
#: T.Resize(interpolation=Image.CUBIC) in the PyTorch DQN tutorial (and the authors' CartPole
#: code) does to a PIL image.
RESAMPLING = {"area": None, "bicubic": Image.Resampling.BICUBIC}
_GREY_WEIGHTS = np.array([0.299, 0.587, 0.114], dtype=np.float32)  # ITU-R BT.601 luma


def _cartpole_x(env: gym.Env, frame_width: int) -> float:
    """Pixel column of the cart's centre in gymnasium's CartPole frame."""
    unwrapped: Any = env.unwrapped
    scale = frame_width / (2 * unwrapped.x_threshold)
    return float(unwrapped.state[0]) * scale + frame_width / 2.0


TRACKERS: dict[str, Callable[[gym.Env, int], float]] = {"cartpole": _cartpole_x}
"""Named functions ``(env, frame width) -> pixel column`` that ``center_on`` can follow."""


def _int_tuple(name: str, value: object, length: int) -> tuple[int, ...]:
    if (
        not isinstance(value, Sequence)
        or isinstance(value, str)
        or len(value) != length
        or any(not isinstance(v, int) or isinstance(v, bool) for v in value)
    ):
        raise ValueError(f"{name}: expected {length} integers, got {value!r}")
    return tuple(int(v) for v in value)


class VecToPixel(gym.Wrapper[np.ndarray, Any, Any, Any], gym.utils.RecordConstructorArgs):
    """Replaces the observation with the env's rendered frame, cropped, resized, differenced.

    Example:
        >>> env = gym.make("CartPole-v1", render_mode="rgb_array")  # doctest: +SKIP
        >>> env = VecToPixel(env, crop=(160, 0, 160, 360), center_on="cartpole",
        ...                  resize=(40, 90), difference=True)  # doctest: +SKIP
        >>> env.observation_space.shape  # doctest: +SKIP
        (40, 90, 3)
    """

    def __init__(
        self,
        env: gym.Env[Any, Any],
        *,
        crop: Sequence[int] | None = None,
        center_on: str | None = None,
        resize: Sequence[int] | None = None,
        resample: str = "area",
        grey: bool = False,
        difference: bool = False,
        mujoco_shadows: bool = False,
    ) -> None:
        """Wraps an env made with ``render_mode="rgb_array"``.

        Renders one frame (after a reset) to learn the frame size, so a missing rendering
        dependency shows up here rather than at the first step.

        Args:
            env: The env.
            crop: ``(top, left, height, width)`` of the kept region, in frame pixels.
            center_on: Name in TRACKERS: the crop window's left edge follows this position
                (centred on it, kept inside the frame); needs ``crop``, whose left is ignored.
            resize: ``(height, width)`` after cropping (area-averaged when shrinking).
            resample: How `resize` interpolates: "area" or "bicubic" (see RESAMPLING).
            grey: One luminance channel instead of three colour channels.
            difference: Observe the current frame minus the previous one.
            mujoco_shadows: Keep MuJoCo's shadows and reflections (off by default: they cost
                most of the rendering time of small frames).

        Raises:
            ValueError: An argument is malformed or the env does not render rgb_array frames.
        """
        gym.utils.RecordConstructorArgs.__init__(
            self,
            crop=crop,
            center_on=center_on,
            resize=resize,
            resample=resample,
            grey=grey,
            difference=difference,
            mujoco_shadows=mujoco_shadows,
        )
        gym.Wrapper.__init__(self, env)
        flags = (("grey", grey), ("difference", difference), ("mujoco_shadows", mujoco_shadows))
        for flag, value in flags:
            if not isinstance(value, bool):
                raise ValueError(f"{flag}: expected true or false, got {value!r}")
        if env.render_mode != "rgb_array":
            raise ValueError(
                f"VecToPixel: expected an env made with render_mode='rgb_array', got "
                f"render_mode={env.render_mode!r}"
            )
        self._crop = None if crop is None else _int_tuple("crop", crop, 4)
        self._resize = None if resize is None else _int_tuple("resize", resize, 2)
        if self._resize is not None and min(self._resize) < 1:
            raise ValueError(f"resize: expected positive sizes, got {resize!r}")
        if resample not in RESAMPLING:
            raise ValueError(f"resample: expected one of {sorted(RESAMPLING)}, got {resample!r}")
        self._resample = RESAMPLING[resample]
        self._tracker = self._check_tracker(center_on)
        self._grey = grey
        self._difference = difference
        model = getattr(env.unwrapped, "model", None)
        if not mujoco_shadows and hasattr(model, "mat_reflectance"):
            disable_shadows_and_reflections(model)

        keep_signals_from_sdl()  # before gymnasium's first render() starts pygame
        env.reset()
        frame = self._render()
        self._check_crop(frame.shape)
        shape = self._process(frame).shape
        if difference:
            self.observation_space = spaces.Box(-1.0, 1.0, shape, np.float32)
        else:
            self.observation_space = spaces.Box(0, 255, shape, np.uint8)
        self._previous: np.ndarray | None = None

    def _check_tracker(self, center_on: str | None) -> Callable[[gym.Env, int], float] | None:
        if center_on is None:
            return None
        if center_on not in TRACKERS:
            raise ValueError(f"center_on: expected one of {sorted(TRACKERS)}, got {center_on!r}")
        if self._crop is None:
            raise ValueError(
                f"crop: expected (top, left, height, width) with center_on={center_on!r}, got None"
            )
        return TRACKERS[center_on]

    def _check_crop(self, frame_shape: tuple[int, ...]) -> None:
        if self._crop is None:
            return
        top, left, height, width = self._crop
        frame_height, frame_width = frame_shape[:2]
        if self._tracker is not None:
            left = 0
        inside = top >= 0 and left >= 0 and top + height <= frame_height
        if not (inside and left + width <= frame_width and height > 0 and width > 0):
            raise ValueError(
                f"crop: expected (top, left, height, width) inside the {frame_height} x "
                f"{frame_width} frame, got {list(self._crop)}"
            )

    def _render(self) -> np.ndarray:
        frame = self.env.render()
        if not isinstance(frame, np.ndarray) or frame.ndim != 3 or frame.shape[2] != 3:
            raise ValueError(
                f"VecToPixel: expected render() to return (H, W, 3) frames, got "
                f"{getattr(frame, 'shape', frame)!r}"
            )
        return frame

    def _process(self, frame: np.ndarray) -> np.ndarray:
        if self._crop is not None:
            top, left, height, width = self._crop
            if self._tracker is not None:
                centre = self._tracker(self.env, frame.shape[1])
                left = int(np.clip(round(centre - width / 2), 0, frame.shape[1] - width))
            frame = frame[top : top + height, left : left + width]
        if self._resize is not None and frame.shape[:2] != self._resize:
            height, width = self._resize
            shrinking = height <= frame.shape[0] and width <= frame.shape[1]
            method = self._resample or (
                Image.Resampling.BOX if shrinking else Image.Resampling.BILINEAR
            )
            frame = np.asarray(Image.fromarray(frame).resize((width, height), method))
        if self._grey:
            frame = (frame.astype(np.float32) @ _GREY_WEIGHTS).round().astype(np.uint8)[..., None]
        return np.ascontiguousarray(frame)

    def _observe(self, first: bool) -> np.ndarray:
        frame = self._process(self._render())
        if not self._difference:
            return frame
        current = frame.astype(np.float32) / 255.0
        previous = current if first or self._previous is None else self._previous
        self._previous = current
        return current - previous

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Resets the env; the first observation of a difference is zero."""
        _, info = self.env.reset(seed=seed, options=options)
        return self._observe(first=True), info

    def step(self, action: Any) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        """Steps the env and observes its new frame."""
        _, reward, terminated, truncated, info = self.env.step(action)
        return self._observe(first=False), reward, terminated, truncated, info
