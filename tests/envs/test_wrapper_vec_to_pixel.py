"""VecToPixel: rendered frames, cropped, resized, grey, differenced."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

from mlagents_modelreg.envs.wrappers import VecToPixel
from mlagents_modelreg.launchers.factory import make_env
from mlagents_modelreg.launchers.spec import EnvSpec, WrapperSpec

SEED = 5
HEIGHT, WIDTH = 20, 40


pytestmark = pytest.mark.usefixtures("run_in_tmp_path")


class PaintEnv(gym.Env[np.ndarray, int]):
    """A 20x40 frame, black but for a 4x4 red square whose left edge is at column x.

    The square starts at a seeded column and moves by the action (0: left 2, 1: right 2).
    Pixel (r, c) of the green channel is r, of the blue channel c, so crops can be located.
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"]}
    observation_space = spaces.Box(0.0, WIDTH, (1,), np.float32)
    action_space = spaces.Discrete(2)

    def __init__(self, render_mode: str | None = "rgb_array") -> None:
        self.render_mode = render_mode
        self.x = 0
        self.renders = 0

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self.x = int(self.np_random.integers(4, WIDTH - 8))
        return np.array([self.x], np.float32), {}

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        self.x = int(np.clip(self.x + (2 if action else -2), 0, WIDTH - 4))
        return np.array([self.x], np.float32), 1.0, False, False, {}

    def render(self) -> np.ndarray:
        self.renders += 1
        frame = np.zeros((HEIGHT, WIDTH, 3), np.uint8)
        frame[:, :, 1] = np.arange(HEIGHT)[:, None]
        frame[:, :, 2] = np.arange(WIDTH)[None, :]
        frame[8:12, self.x : self.x + 4, 0] = 255
        return frame


def test_full_frame_by_default() -> None:
    env = VecToPixel(PaintEnv())
    assert env.observation_space == spaces.Box(0, 255, (HEIGHT, WIDTH, 3), np.uint8)
    obs, _ = env.reset(seed=SEED)
    assert obs.dtype == np.uint8 and env.observation_space.contains(obs)
    np.testing.assert_array_equal(obs, env.unwrapped.render())


def test_fixed_crop_and_resize() -> None:
    env = VecToPixel(PaintEnv(), crop=(4, 10, 8, 16), resize=(4, 8))
    assert env.observation_space.shape == (4, 8, 3)
    obs, _ = env.reset(seed=SEED)
    # 2x2 blocks are averaged: green = mean of rows 4+2i, 5+2i; blue of columns 10+2j, 11+2j.
    np.testing.assert_allclose(obs[:, 0, 1], [4.5, 6.5, 8.5, 10.5], atol=0.5)
    np.testing.assert_allclose(obs[0, :, 2], np.arange(10.5, 26, 2), atol=0.5)


def test_grey_has_one_luminance_channel() -> None:
    env = VecToPixel(PaintEnv(), grey=True)
    obs, _ = env.reset(seed=SEED)
    assert obs.shape == (HEIGHT, WIDTH, 1)
    frame = env.unwrapped.render().astype(np.float32)
    expected = frame @ np.array([0.299, 0.587, 0.114], np.float32)
    np.testing.assert_allclose(obs[..., 0], expected, atol=0.51)


def test_bicubic_resize_is_pils_bicubic() -> None:
    from PIL import Image

    area = VecToPixel(PaintEnv(), resize=(10, 20))
    bicubic = VecToPixel(PaintEnv(), resize=(10, 20), resample="bicubic")
    area_frame, _ = area.reset(seed=SEED)
    bicubic_frame, _ = bicubic.reset(seed=SEED)
    source = area.env.render()
    expected = np.asarray(Image.fromarray(source).resize((20, 10), Image.Resampling.BICUBIC))
    np.testing.assert_array_equal(bicubic_frame, expected)
    assert bicubic_frame.shape == area_frame.shape == (10, 20, 3)
    assert not np.array_equal(bicubic_frame, area_frame)


def test_difference_is_zero_first_then_current_minus_previous() -> None:
    env = VecToPixel(PaintEnv(), difference=True)
    assert env.observation_space == spaces.Box(-1.0, 1.0, (HEIGHT, WIDTH, 3), np.float32)
    obs, _ = env.reset(seed=SEED)
    np.testing.assert_array_equal(obs, 0.0)
    x = env.unwrapped.x
    obs, *_ = env.step(1)
    red = obs[..., 0]
    np.testing.assert_array_equal(red[9, x : x + 2], -1.0)  # the square left these columns
    np.testing.assert_array_equal(red[9, x + 4 : x + 6], 1.0)  # and entered these
    np.testing.assert_array_equal(obs[..., 1:], 0.0)
    assert env.observation_space.contains(obs)
    obs, _ = env.reset()
    np.testing.assert_array_equal(obs, 0.0)


def test_crop_follows_a_tracked_position(monkeypatch: pytest.MonkeyPatch) -> None:
    from mlagents_modelreg.envs.wrappers import vec_to_pixel

    trackers = dict(vec_to_pixel.TRACKERS, square=lambda env, width: env.unwrapped.x + 2)
    monkeypatch.setattr(vec_to_pixel, "TRACKERS", trackers)
    env = VecToPixel(PaintEnv(), crop=(6, 0, 8, 12), center_on="square")
    obs, _ = env.reset(seed=SEED)
    for action in (1, 1, 0, 1):
        x = env.unwrapped.x
        left = int(np.clip(x + 2 - 6, 0, WIDTH - 12))
        np.testing.assert_array_equal(obs[0, :, 2], np.arange(left, left + 12))
        obs, *_ = env.step(action)


def test_same_seed_same_frames() -> None:
    first, second = VecToPixel(PaintEnv()), VecToPixel(PaintEnv())
    np.testing.assert_array_equal(first.reset(seed=SEED)[0], second.reset(seed=SEED)[0])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"crop": (0, 0, 10)}, r"^crop: expected 4 integers, got \(0, 0, 10\)$"),
        (
            {"crop": (15, 0, 10, 10)},
            r"^crop: expected \(top, left, height, width\) inside the 20 x 40 frame, "
            r"got \[15, 0, 10, 10\]$",
        ),
        ({"resize": (0, 4)}, r"^resize: expected positive sizes, got \(0, 4\)$"),
        ({"resize": "84"}, "^resize: expected 2 integers, got '84'$"),
        ({"resample": "cubic"}, r"^resample: expected one of \['area', 'bicubic'\], got 'cubic'$"),
        (
            {"center_on": "ball", "crop": (0, 0, 4, 4)},
            r"^center_on: expected one of \['cartpole'\], got 'ball'$",
        ),
        (
            {"center_on": "cartpole"},
            r"^crop: expected \(top, left, height, width\) with center_on='cartpole', got None$",
        ),
        ({"grey": 1}, "^grey: expected true or false, got 1$"),
    ],
)
def test_bad_arguments_are_refused_quoting_them(kwargs: dict[str, Any], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        VecToPixel(PaintEnv(), **kwargs)


def test_needs_rgb_array_rendering() -> None:
    with pytest.raises(
        ValueError,
        match=r"^VecToPixel: expected an env made with render_mode='rgb_array', "
        r"got render_mode=None$",
    ):
        VecToPixel(PaintEnv(render_mode=None))


def test_cartpole_paper_crop_is_centred_on_the_cart() -> None:
    pytest.importorskip("pygame", reason="gymnasium's CartPole renders with pygame")
    spec = EnvSpec(
        "CartPole-v1",
        wrappers=(
            WrapperSpec(
                "vec_to_pixel",
                {"crop": [160, 0, 160, 360], "center_on": "cartpole", "resize": [40, 90]},
            ),
        ),
    )
    env = make_env(spec)
    obs, _ = env.reset(seed=SEED)
    assert obs.shape == (40, 90, 3)
    dark = obs.sum(axis=2) < 100  # the black cart
    columns = np.flatnonzero(dark.any(axis=0))
    assert abs((columns.min() + columns.max()) / 2 - 45) <= 2
    env.close()


def test_mujoco_frames_render_headless_at_84x84() -> None:
    spec = EnvSpec(
        "HalfCheetah-v5",
        kwargs={"width": 84, "height": 84},
        wrappers=(WrapperSpec("vec_to_pixel"),),
    )
    env = make_env(spec)
    obs, _ = env.reset(seed=SEED)
    assert obs.shape == (84, 84, 3) and obs.dtype == np.uint8 and obs.std() > 10
    assert env.unwrapped.model.vis.quality.shadowsize == 0
    env.close()
