"""Tests of the MuJoCo 3DBall / 3DBallHard stand-ins."""

from __future__ import annotations

import math
import re

import mujoco
import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.vector import AutoresetMode

from mlagents_modelreg.envs.ball3d import (
    BEHAVIOR_NAMES,
    MAX_DECISIONS,
    NUM_STACKED,
    Ball3DVectorEnv,
    _unity_rotation_sequence,
    _unity_rotation_steps,
    _unity_to_mujoco_quat,
    make_ball3d,
)

ONE_STEP = math.sin(math.radians(1.0))


def balance(obs: np.ndarray) -> np.ndarray:
    """PD controller on 3DBall observations: tilts the cube to roll the ball back to the centre."""
    rot_z, rot_x, dx, dz, vx, vz = (obs[:, i] for i in (0, 1, 2, 4, 5, 7))
    a0 = 20.0 * (0.05 * dx + 0.1 * vx - rot_z)
    a1 = 20.0 * (-(0.05 * dz + 0.1 * vz) - rot_x)
    return np.clip(np.stack((a0, a1), axis=1), -1.0, 1.0)


def unity_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix of a Unity quaternion (x, y, z, w)."""
    x, y, z, w = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def run_random(env: Ball3DVectorEnv, steps: int, seed: int) -> list:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(steps):
        obs, reward, term, trunc, _ = env.step(rng.uniform(-1.5, 1.5, (env.num_envs, 2)))
        out.append((obs, reward, term, trunc))
    return out


def test_spaces_and_shapes() -> None:
    easy = Ball3DVectorEnv(seed=0)
    assert easy.num_envs == 12
    assert easy.single_observation_space == spaces.Box(-np.inf, np.inf, (8,), np.float32)
    assert easy.single_action_space == spaces.Box(-1.0, 1.0, (2,), np.float32)
    assert easy.action_space.shape == (12, 2)
    assert easy.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    obs, info = easy.reset()
    assert obs.shape == (12, 8) and obs.dtype == np.float32 and info == {}
    assert easy.observation_space.contains(obs)

    hard = Ball3DVectorEnv(num_areas=3, hard=True, seed=0)
    assert isinstance(hard.single_observation_space, spaces.Tuple)
    assert [s.shape for s in hard.single_observation_space] == [(27,), (18,)]
    obs, _ = hard.reset()
    assert [o.shape for o in obs] == [(3, 27), (3, 18)]
    assert all(o.dtype == np.float32 for o in obs)
    assert hard.observation_space.contains(obs)
    obs, reward, term, trunc, info = hard.step(np.zeros((3, 2)))
    assert reward.shape == term.shape == trunc.shape == (3,) and term.dtype == bool
    assert hard.observation_names[0].endswith("PositionDelta")
    assert hard.observation_names[1].endswith("Rotation")


def test_make_ball3d() -> None:
    assert BEHAVIOR_NAMES == ("3DBall", "3DBallHard")
    env = make_ball3d("3DBallHard", num_areas=2, seed=1)
    assert env.hard and env.num_envs == 2 and env.behavior_name == "3DBallHard"
    assert not make_ball3d("3DBall").hard
    with pytest.raises(ValueError, match="3DBall, 3DBallHard"):
        make_ball3d("3DBallHarder")


def test_reset_state() -> None:
    env = Ball3DVectorEnv(seed=3)
    obs, _ = env.reset()
    assert np.all(obs[:, 3] == 4.0)
    assert np.all(np.abs(obs[:, (2, 4)]) <= 1.5)
    assert np.all(obs[:, 5:] == 0.0)
    limit = math.sin(math.radians(5.0)) + 1e-6
    assert np.all(np.abs(obs[:, :2]) <= limit)
    quats = env.platform_rotation
    np.testing.assert_allclose(np.linalg.norm(quats, axis=1), 1.0)
    assert np.all(np.abs(quats[:, 1]) < 0.01)


def test_unity_to_mujoco_rotation() -> None:
    rng = np.random.default_rng(0)
    swap = np.array([[1, 0, 0], [0, 0, 1], [0, 1, 0]])
    for _ in range(20):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        mat = np.zeros(9)
        mujoco.mju_quat2Mat(mat, _unity_to_mujoco_quat(q[None])[0])
        v = rng.normal(size=3)
        np.testing.assert_allclose(mat.reshape(3, 3) @ (swap @ v), swap @ (unity_matrix(q) @ v))


def test_bulk_rotation_matches_unity_steps() -> None:
    rng = np.random.default_rng(1)
    n = 400
    q = rng.normal(size=(n, 4)) * (0.2, 0.02, 0.2, 1.0)
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    angle_z = rng.choice([-2.0, 0.0, 2.0, 1.3, -0.7], n)
    angle_x = rng.choice([-2.0, 0.0, 2.0, 0.4, -1.9], n)
    bulk = _unity_rotation_sequence(q, angle_z, angle_x)
    for i in range(n):
        np.testing.assert_allclose(bulk[:, i], _unity_rotation_steps(q[i], angle_z[i], angle_x[i]))


def test_rotation_limit() -> None:
    env = Ball3DVectorEnv(num_areas=4, seed=5)
    env.reset()
    signs = np.array([[1, 1], [-1, -1], [1, -1], [-1, 1]], dtype=float)
    peak = np.zeros(2)
    for _ in range(60):
        obs, *_ = env.step(signs)
        peak = np.maximum(peak, np.abs(obs[:, :2]).max(axis=0))
    assert np.all(peak > 0.25)
    assert np.all(peak < 0.25 + ONE_STEP + 1e-3)


def test_alive_reward_and_fall() -> None:
    env = Ball3DVectorEnv(num_areas=3, seed=2)
    env.reset()
    rewards = []
    for _ in range(200):
        obs, reward, term, trunc, _ = env.step(np.tile([1.0, 0.0], (3, 1)))
        assert not trunc.any()
        if term[0]:
            break
        rewards.append(reward[0])
    else:
        pytest.fail("the ball never fell off a cube tilted as far as it goes")
    assert reward[0] == -1.0
    assert rewards and np.all(np.array(rewards) == pytest.approx(0.1))
    dx, dy, dz = obs[0, 2:5]
    assert dy < -2.0 or abs(dx) > 3.0 or abs(dz) > 3.0
    assert dx < 0.0


def test_truncation_at_max_decisions() -> None:
    env = Ball3DVectorEnv(num_areas=2, seed=4)
    obs, _ = env.reset()
    total = np.zeros(2)
    for t in range(1, MAX_DECISIONS + 1):
        obs, reward, term, trunc, _ = env.step(balance(obs))
        total += reward
        assert not term.any()
        assert trunc.all() == (t == MAX_DECISIONS) and trunc.any() == (t == MAX_DECISIONS)
    np.testing.assert_allclose(total, 100.0)
    obs, reward, term, trunc, _ = env.step(balance(obs))
    assert np.all(reward == 0.0) and not term.any() and not trunc.any()
    assert np.all(obs[:, 3] == 4.0) and np.all(env.episode_decisions == 0)


def test_next_step_autoreset_ignores_action() -> None:
    envs = [Ball3DVectorEnv(num_areas=2, seed=7) for _ in range(2)]
    for env in envs:
        env.reset()
    push = np.array([[1.0, 0.0], [0.0, 0.0]])
    for _ in range(200):
        results = [env.step(push) for env in envs]
        if results[0][2][0]:
            break
    assert results[0][2][0] and results[0][1][0] == -1.0
    assert envs[0].episode_decisions[0] > 0

    pairs = zip(envs, (1.0, -1.0), strict=True)
    outs = [env.step(np.array([[a, -a], [0.0, 0.0]])) for env, a in pairs]
    for obs, reward, term, trunc, _ in outs:
        assert reward[0] == 0.0 and not term[0] and not trunc[0]
        assert obs[0, 3] == 4.0 and np.all(obs[0, 5:] == 0.0)
        assert abs(obs[0, 2]) <= 1.5 and abs(obs[0, 4]) <= 1.5
    np.testing.assert_array_equal(outs[0][0], outs[1][0])
    np.testing.assert_array_equal(envs[0].platform_rotation, envs[1].platform_rotation)
    assert envs[0].episode_decisions[0] == 0
    obs, reward, *_ = envs[0].step(np.zeros((2, 2)))
    assert reward[0] == pytest.approx(0.1) and envs[0].episode_decisions[0] == 1


def test_determinism() -> None:
    a = Ball3DVectorEnv(num_areas=4, seed=11)
    b = Ball3DVectorEnv(num_areas=4)
    a.reset()
    b.reset(seed=11)
    run_a, run_b = run_random(a, 150, 0), run_random(b, 150, 0)
    assert sum(r[2].sum() for r in run_a) > 0
    for ra, rb in zip(run_a, run_b, strict=True):
        for x, y in zip(ra, rb, strict=True):
            np.testing.assert_array_equal(x, y)

    a.reset(seed=11)
    again = run_random(a, 150, 0)
    for ra, rb in zip(run_a, again, strict=True):
        np.testing.assert_array_equal(ra[0], rb[0])

    first, _ = a.reset(seed=12)
    assert not np.array_equal(first, run_a[0][0])
    other = run_random(a, 20, 0)
    assert not np.array_equal(other[-1][0], run_a[19][0])


def test_areas_have_own_streams() -> None:
    small, _ = Ball3DVectorEnv(num_areas=3, seed=21).reset()
    big, _ = Ball3DVectorEnv(num_areas=12, seed=21).reset()
    np.testing.assert_array_equal(small, big[:3])
    assert len({tuple(row) for row in big}) == 12
    per_area, _ = Ball3DVectorEnv(num_areas=2).reset(seed=[5, 5])
    np.testing.assert_array_equal(per_area[0], per_area[1])
    with pytest.raises(ValueError, match="expected 2 seeds"):
        Ball3DVectorEnv(num_areas=2).reset(seed=[1, 2, 3])


def test_parameters_take_effect_at_next_reset() -> None:
    env = Ball3DVectorEnv(num_areas=2, seed=8)
    env.reset()
    assert env.environment_parameters == {"mass": 1.0, "scale": 1.0}
    env.set_environment_parameters({"mass": 3.0, "scale": 0.5, "gravity_hint": 2})
    assert env.environment_parameters == {"mass": 3.0, "scale": 0.5, "gravity_hint": 2.0}
    np.testing.assert_array_equal(env.ball_mass, [1.0, 1.0])
    np.testing.assert_array_equal(env.ball_radius, [0.5, 0.5])

    for _ in range(200):
        _, _, term, *_ = env.step(np.array([[1.0, 0.0], [0.0, 0.0]]))
        if term[0]:
            break
    env.step(np.zeros((2, 2)))
    np.testing.assert_array_equal(env.ball_mass, [3.0, 1.0])
    np.testing.assert_array_equal(env.ball_radius, [0.25, 0.5])
    body = env.mj_model.body("ball0").id
    np.testing.assert_allclose(env.mj_model.body_inertia[body], 0.4 * 3.0 * 0.25**2)
    assert env.mj_model.body_invweight0[body, 0] == pytest.approx(1 / 3.0)

    env.reset()
    np.testing.assert_array_equal(env.ball_mass, [3.0, 3.0])
    obs, _ = env.reset()
    for _ in range(150):
        obs, *_ = env.step(balance(obs))
    np.testing.assert_allclose(obs[:, 3], 2.5 + 0.25, atol=0.02)


@pytest.mark.parametrize("key", ["mass", "scale"])
@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf])
def test_invalid_parameters(key: str, value: float) -> None:
    env = Ball3DVectorEnv(num_areas=1)
    with pytest.raises(ValueError, match=rf"'{key}'.*expected .*> 0, got {value!r}"):
        env.set_environment_parameters({key: value})
    assert env.environment_parameters == {"mass": 1.0, "scale": 1.0}


def test_invalid_actions() -> None:
    env = Ball3DVectorEnv(num_areas=2, seed=0)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros((2, 2)))
    env.reset()
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([[0.0, np.nan], [0.0, 0.0]]))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([[0.0, 0.0], [np.inf, 0.0]]))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros((3, 2)))


def test_actions_are_clamped() -> None:
    a, b = Ball3DVectorEnv(num_areas=2, seed=3), Ball3DVectorEnv(num_areas=2, seed=3)
    a.reset()
    b.reset()
    for _ in range(30):
        oa = a.step(np.array([[7.0, -3.0], [0.5, -20.0]]))[0]
        ob = b.step(np.array([[1.0, -1.0], [0.5, -1.0]]))[0]
        np.testing.assert_array_equal(oa, ob)


def test_hard_stacking_matches_easy() -> None:
    easy = Ball3DVectorEnv(num_areas=3, seed=9)
    hard = Ball3DVectorEnv(num_areas=3, hard=True, seed=9)
    obs_e, _ = easy.reset()
    (pos, rot), _ = hard.reset()
    np.testing.assert_array_equal(pos[:, :-3], 0.0)
    np.testing.assert_array_equal(rot[:, :-2], 0.0)
    history = [obs_e]
    rng = np.random.default_rng(0)
    resets = 0
    for t in range(120):
        act = balance(obs_e) if t < 60 else rng.uniform(-1, 1, (3, 2))
        obs_e, r_e, term_e, trunc_e, _ = easy.step(act)
        (pos, rot), r_h, term_h, trunc_h, _ = hard.step(act)
        np.testing.assert_array_equal(r_e, r_h)
        np.testing.assert_array_equal(term_e, term_h)
        np.testing.assert_array_equal(trunc_e, trunc_h)
        history.append(obs_e)
        frames_p = pos.reshape(3, NUM_STACKED, 3)
        frames_r = rot.reshape(3, NUM_STACKED, 2)
        np.testing.assert_array_equal(frames_p[:, -1], obs_e[:, 2:5])
        np.testing.assert_array_equal(frames_r[:, -1], obs_e[:, :2])
        for i in range(3):
            age = min(hard.episode_decisions[i], NUM_STACKED - 1)
            for back in range(1, NUM_STACKED):
                expected = history[-1 - back][i] if back <= age else np.zeros(8, np.float32)
                np.testing.assert_array_equal(frames_p[i, -1 - back], expected[2:5])
                np.testing.assert_array_equal(frames_r[i, -1 - back], expected[:2])
        resets += int((history[-1][:, 3] == 4.0).sum()) if t > 0 else 0
    assert resets > 0


@pytest.mark.parametrize(
    ("friction", "fraction_of_g_sin", "substeps"),
    # rolling without slipping; sliding without friction; rolling on a stiffer contact
    [(0.6, 5 / 7, 1), (0.0, 1.0, 1), (0.6, 5 / 7, 4)],
)
def test_rolling_acceleration(friction: float, fraction_of_g_sin: float, substeps: int) -> None:
    env = Ball3DVectorEnv(
        num_areas=1,
        seed=3,
        friction=friction,
        physics_substeps=substeps,
        contact_time_constant=0.04 / substeps,
    )
    env.reset()
    normal = unity_matrix(env.platform_rotation[0]) @ np.array([0.0, 1.0, 0.0])
    sin_tilt = math.sqrt(1.0 - normal[1] ** 2)
    vel = []
    for _ in range(25):
        obs, _, term, *_ = env.step(np.zeros((1, 2)))
        assert not term[0]
        vel.append(obs[0, 5:])
    accel = np.linalg.norm(np.diff(np.array(vel)[12:], axis=0), axis=1) / 0.1
    # Mean over 1.2 s: a sliding ball on a soft contact judders a little from step to step.
    assert accel.mean() == pytest.approx(fraction_of_g_sin * 9.81 * sin_tilt, rel=0.03)
    assert accel.std() < 0.05 * accel.mean()


def _resting_height(**physics: float) -> float:
    env = Ball3DVectorEnv(num_areas=1, seed=0, **physics)
    env.reset()
    env._quat[0] = (0.0, 0.0, 0.0, 1.0)  # level, so the ball comes to rest where it lands
    for _ in range(60):
        obs, *_ = env.step(np.zeros((1, 2)))
    return float(obs[0, 3])


def test_a_softer_contact_lets_the_ball_rest_deeper() -> None:
    default = _resting_height()
    assert default == pytest.approx(2.5 + 0.5, abs=1e-3)
    assert _resting_height(contact_time_constant=0.2) < default - 3e-3


def test_substeps_allow_a_stiffer_contact() -> None:
    default = _resting_height()
    stiff = _resting_height(physics_substeps=4, contact_time_constant=0.01)
    assert default < stiff <= 2.5 + 0.5 + 1e-6
    # the same contact on finer steps: the same resting depth
    assert _resting_height(physics_substeps=4) == pytest.approx(default, abs=2e-4)


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("friction", -0.1, "friction: expected a finite number >= 0, got -0.1"),
        ("friction", math.nan, "friction: expected a finite number >= 0, got nan"),
        ("friction", "0.6", "friction: expected a finite number >= 0, got '0.6'"),
        (
            "contact_time_constant",
            0.02,
            "contact_time_constant: expected a finite number >= 0.04, got 0.02",
        ),
        ("physics_substeps", 0, "physics_substeps: expected an int from 1 to 100, got 0"),
        ("physics_substeps", 2.0, "physics_substeps: expected an int from 1 to 100, got 2.0"),
    ],
)
def test_invalid_physics_options(key: str, value: object, message: str) -> None:
    with pytest.raises(ValueError, match=re.escape(message)):
        Ball3DVectorEnv(num_areas=1, **{key: value})


def test_the_stiffest_contact_follows_the_substep() -> None:
    Ball3DVectorEnv(num_areas=1, physics_substeps=4, contact_time_constant=0.01)
    with pytest.raises(ValueError, match=re.escape("expected a finite number >= 0.01, got 0.005")):
        Ball3DVectorEnv(num_areas=1, physics_substeps=4, contact_time_constant=0.005)


def test_ball_spin_across_reset() -> None:
    for reset_spin in (False, True):
        env = Ball3DVectorEnv(num_areas=1, seed=2, reset_ball_spin=reset_spin)
        env.reset()
        while not env.step(np.array([[1.0, 0.0]]))[2][0]:
            pass
        spin = env.mj_data.qvel[3:].copy()
        assert np.linalg.norm(spin) > 1.0
        env.step(np.zeros((1, 2)))
        np.testing.assert_array_equal(env.mj_data.qvel[:3], 0.0)
        if reset_spin:
            np.testing.assert_array_equal(env.mj_data.qvel[3:], 0.0)
        else:
            assert np.linalg.norm(env.mj_data.qvel[3:]) > 1.0
    env.reset()
    np.testing.assert_array_equal(env.mj_data.qvel, 0.0)
