"""MuJoCo stand-ins for Unity ML-Agents' 3DBall and 3DBallHard example environments.

One :class:`Ball3DVectorEnv` simulates every agent area of the Unity scene (12 by default) in a
single MuJoCo model; one vector slot is one area. The rules follow Unity's ``Ball3DAgent`` and
``Ball3DHardAgent`` scripts and the ``3DBall`` prefabs:

* The agent is a kinematic cube of edge 5 (the prefab's ``Agent`` object: a unit ``BoxCollider``
  scaled by 5); the ball is a sphere of radius ``0.5 * scale`` and mass ``mass``, with no linear
  drag and angular drag 0.01. Gravity is 9.81 and the physics step Unity's default 0.02 s.
  Friction is 0.6, PhysX's default material (``friction``; the ball's own material in Unity's
  prefab is not published with the example, see docs/results/3dball/unity-comparison.md).
* A decision lasts 5 physics steps and its action is applied on each of them (Unity's
  ``DecisionRequester`` with ``TakeActionsBetweenDecisions``): the cube turns by
  ``2 * clamp(a0, -1, 1)`` degrees about its local z axis and then by ``2 * clamp(a1, -1, 1)``
  degrees about its local x axis, each only while the matching component of its Unity quaternion
  is below 0.25 (turning positive) or above -0.25 (turning negative).
* The ball is lost when, relative to the cube centre, ``dy < -2``, ``|dx| > 3`` or ``|dz| > 3``
  (checked after every physics step): that decision's reward is -1 and the episode terminates.
  Any other decision earns 0.1. After 1000 decisions (Unity's ``MaxStep`` of 5000 physics steps)
  the episode is truncated.
* Reset: cube upright, turned by U(-10, 10) degrees about x and then about z; ball at
  cube + (U(-1.5, 1.5), 4, U(-1.5, 1.5)) with zero linear velocity. Like Unity, which only sets
  ``Rigidbody.velocity``, the ball keeps its spin across an area's reset unless
  ``reset_ball_spin=True``; a full :meth:`Ball3DVectorEnv.reset` always starts at rest.

All observations are in Unity's frame (x right, y up, z forward; MuJoCo's frame is z-up, so
Unity ``(x, y, z)`` is MuJoCo ``(x, z, y)``) and quaternions use Unity's ``(x, y, z, w)``.

* 3DBall: ``Box((8,))`` = ``[rot.z, rot.x, dx, dy, dz, vx, vy, vz]``: two components of the cube's
  quaternion, ball position minus cube position and ball velocity.
* 3DBallHard: no velocity; two stacked observations, in the order ML-Agents sorts the sensors
  by name (``...PositionDelta`` before ``...Rotation``): observation 0 is the position delta
  ``(dx, dy, dz)`` of the last 9 decisions (27 floats), observation 1 the rotation
  ``(rot.z, rot.x)`` of the last 9 decisions (18 floats). Frames go oldest to newest, and the
  stack starts each episode filled with zeros, as ML-Agents' ``StackingSensor`` does.

Deviations from Unity: Unity runs the agent's check before the physics step of the same
``FixedUpdate``, so it notices a lost ball one physics step later than here (a fall in the last
physics step of a decision is reported on the next decision in Unity). MuJoCo's contacts are
soft (time constant two physics steps, ``contact_time_constant``), PhysX's are rigid: the ball
rests under 1 mm deep in the cube, a landing is absorbed over a few physics steps rather than at
once, and a ball dropped from 1 unit above the cube rebounds at about 0.28 of its impact speed
(Unity's bounciness 0 gives no rebound).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import mujoco
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

BEHAVIOR_NAMES: tuple[str, str] = ("3DBall", "3DBallHard")
DECISION_PERIOD = 5
MAX_DECISIONS = 1000
PHYSICS_TIMESTEP = 0.02
NUM_STACKED = 9
CUBE_SIZE = 5.0
BALL_RADIUS = 0.5
FRICTION = 0.6
ANGULAR_DRAG = 0.01
ROTATION_LIMIT = 0.25
REWARD_ALIVE = 0.1
REWARD_FALL = -1.0
DEFAULT_PARAMETERS: dict[str, float] = {"mass": 1.0, "scale": 1.0}
MIN_CONTACT_TIME_CONSTANT = 2 * PHYSICS_TIMESTEP

_AREA_SPACING = 20.0
_EASY_OBSERVATION_NAMES = ("VectorSensor_size8",)
_HARD_OBSERVATION_NAMES = (
    "StackingSensor_size9_ObservableAttribute:Ball3DHardAgent.PositionDelta",
    "StackingSensor_size9_ObservableAttribute:Ball3DHardAgent.Rotation",
)

Observation = np.ndarray | tuple[np.ndarray, np.ndarray]


def _model_xml(
    num_areas: int, friction: float, contact_time_constant: float, timestep: float
) -> str:
    """MJCF text of the scene: one mocap cube and one free ball per area.

    Balls collide only with cubes (contype/conaffinity), so areas cannot interact.
    """
    half = CUBE_SIZE / 2
    bodies = []
    for i in range(num_areas):
        x = i * _AREA_SPACING
        bodies.append(
            f'<body name="cube{i}" mocap="true" pos="{x} 0 0">'
            f'<geom name="cube{i}" type="box" size="{half} {half} {half}" contype="2" '
            f'conaffinity="1"/></body>'
            f'<body name="ball{i}" pos="{x} 0 4"><freejoint name="ball{i}"/>'
            f'<geom name="ball{i}" type="sphere" size="{BALL_RADIUS}" mass="1" contype="1" '
            f'conaffinity="2"/></body>'
        )
    return (
        '<mujoco model="ball3d">'
        f'<option timestep="{timestep}" gravity="0 0 -9.81"/>'
        f'<default><geom condim="3" friction="{friction} 0 0" solref="{contact_time_constant} 1"/>'
        "</default>"
        f"<worldbody>{''.join(bodies)}</worldbody></mujoco>"
    )


def _check_physics_option(key: str, value: object, *, minimum: float) -> None:
    """Raises ValueError unless `value` is a finite real number of at least `minimum`."""
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float))
        or not math.isfinite(value)
        or value < minimum
    ):
        raise ValueError(f"{key}: expected a finite number >= {minimum:g}, got {value!r}")


def _unity_to_mujoco_quat(q: np.ndarray) -> np.ndarray:
    """Unity ``(x, y, z, w)`` quaternions (left-handed, y up) to MuJoCo ``(w, x, y, z)`` (z up).

    Swapping the y and z axes is a reflection, which flips the sign of the rotation angle.
    """
    return np.stack((q[:, 3], -q[:, 0], -q[:, 2], -q[:, 1]), axis=1)


def _unity_rotation_steps(
    q: Sequence[float], angle_z: float, angle_x: float
) -> list[tuple[float, float, float, float]]:
    """One cube's orientations after each physics step of a decision, exactly as Unity does it.

    Each step runs ``Ball3DAgent.OnActionReceived``: turn about local z if ``rotation.z`` is
    below the limit (positive turn) or above minus the limit (negative turn), then the same for
    x, reading the orientation left by the z turn.

    Args:
        q: Current Unity quaternion ``(x, y, z, w)``.
        angle_z: Degrees per physics step about the local z axis.
        angle_x: Degrees per physics step about the local x axis.

    Returns:
        ``DECISION_PERIOD`` quaternions ``(x, y, z, w)``.
    """
    half_z, half_x = math.radians(angle_z) / 2, math.radians(angle_x) / 2
    sz, cz, sx, cx = math.sin(half_z), math.cos(half_z), math.sin(half_x), math.cos(half_x)
    x, y, z, w = (float(c) for c in q)
    out = []
    for _ in range(DECISION_PERIOD):
        if (z < ROTATION_LIMIT and angle_z > 0) or (z > -ROTATION_LIMIT and angle_z < 0):
            x, y, z, w = cz * x + sz * y, cz * y - sz * x, cz * z + sz * w, cz * w - sz * z
        if (x < ROTATION_LIMIT and angle_x > 0) or (x > -ROTATION_LIMIT and angle_x < 0):
            x, y, z, w = cx * x + sx * w, cx * y + sx * z, cx * z - sx * y, cx * w - sx * x
        out.append((x, y, z, w))
    return out


def _unity_rotation_sequence(q: np.ndarray, angle_z: np.ndarray, angle_x: np.ndarray) -> np.ndarray:
    """Cube orientations after each physics step of one decision, for all areas at once.

    Gives the result of :func:`_unity_rotation_steps` for every area.

    Away from the rotation limits every physics step multiplies the quaternion on the right by
    the same ``AngleAxis(z) * AngleAxis(x)``, so all steps are computed as matrix products and
    Unity's limit checks are verified afterwards; areas where a check fails are redone step by
    step.

    Args:
        q: ``(n, 4)`` current Unity quaternions ``(x, y, z, w)``.
        angle_z: ``(n,)`` degrees per physics step about the local z axis.
        angle_x: ``(n,)`` degrees per physics step about the local x axis.

    Returns:
        ``(DECISION_PERIOD, n, 4)`` quaternions, one per physics step.
    """
    n = q.shape[0]
    half_z = np.radians(angle_z) / 2
    half_x = np.radians(angle_x) / 2
    sz, cz = np.sin(half_z), np.cos(half_z)
    sx, cx = np.sin(half_x), np.cos(half_x)
    rx, ry, rz, rw = sx * cz, sx * sz, cx * sz, cx * cz
    right = np.stack(
        (rw, rz, -ry, rx, -rz, rw, rx, ry, ry, -rx, rw, rz, -rx, -ry, -rz, rw), axis=1
    ).reshape(n, 4, 4)
    seq = np.empty((DECISION_PERIOD + 1, n, 4))
    seq[0] = q
    for k in range(DECISION_PERIOD):
        seq[k + 1] = np.matmul(right, seq[k][:, :, None])[:, :, 0]
    before = seq[:-1]
    x_after_z = cz * before[:, :, 0] + sz * before[:, :, 1]
    ok = (np.sign(angle_z) * before[:, :, 2] < ROTATION_LIMIT) & (
        np.sign(angle_x) * x_after_z < ROTATION_LIMIT
    )
    out = seq[1:]
    for i in np.flatnonzero(~ok.all(axis=0)):
        out[:, i] = _unity_rotation_steps(q[i], angle_z[i], angle_x[i])
    return out


def _angle_axis_product(angle_x: float, angle_z: float) -> np.ndarray:
    """Unity's ``identity * AngleAxis(angle_x, right) * AngleAxis(angle_z, forward)`` (degrees)."""
    hx, hz = math.radians(angle_x) / 2, math.radians(angle_z) / 2
    sx, cx, sz, cz = math.sin(hx), math.cos(hx), math.sin(hz), math.cos(hz)
    return np.array([sx * cz, -sx * sz, cx * sz, cx * cz])


def _mj_to_unity(v: np.ndarray) -> np.ndarray:
    """MuJoCo ``(x, y, z)`` vectors (rows) to Unity ``(x, y, z)``."""
    return v[:, (0, 2, 1)]


def _validated_parameters(parameters: Mapping[str, Any]) -> dict[str, float]:
    """Checks environment parameters and converts them to floats.

    Raises:
        TypeError: ``parameters`` is not a mapping with string keys, or a value is not a number.
        ValueError: ``mass`` or ``scale`` is not a finite number above 0.
    """
    if not isinstance(parameters, Mapping):
        raise TypeError(f"expected a mapping of parameter names to floats, got {parameters!r}")
    out = {}
    for key, value in parameters.items():
        if not isinstance(key, str):
            raise TypeError(f"environment parameter names must be str, got {key!r}")
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise TypeError(
                f"environment parameter {key!r}: expected a number, got {value!r}"
            ) from None
        if key in DEFAULT_PARAMETERS and not (math.isfinite(number) and number > 0):
            raise ValueError(
                f"environment parameter {key!r}: expected a finite number > 0, got {value!r}"
            )
        out[key] = number
    return out


class Ball3DVectorEnv(VectorEnv):
    """Unity's 3DBall (or 3DBallHard) scene as a vector environment, one slot per agent area.

    Autoreset follows gymnasium's ``NEXT_STEP`` mode: the step that ends a slot's episode
    returns its final observation with ``terminated`` or ``truncated`` set; on the next call to
    :meth:`step` that slot ignores its action and returns its reset observation with reward 0
    and both flags ``False``.

    Spaces (per slot): action ``Box(-1, 1, (2,), float32)`` (values outside are clamped, as Unity
    does); observation ``Box(-inf, inf, (8,), float32)`` for 3DBall, and
    ``Tuple((Box((27,)), Box((18,))))`` for 3DBallHard (position-delta stack, rotation stack).
    """

    metadata: dict[str, Any] = {
        "autoreset_mode": AutoresetMode.NEXT_STEP,
        "render_modes": [],
    }

    def __init__(
        self,
        *,
        num_areas: int = 12,
        hard: bool = False,
        seed: int | None = None,
        reset_ball_spin: bool = False,
        friction: float = FRICTION,
        contact_time_constant: float = MIN_CONTACT_TIME_CONSTANT,
        physics_substeps: int = 1,
    ) -> None:
        """Builds the scene; call :meth:`reset` before :meth:`step`.

        Args:
            num_areas: Number of agent areas (vector slots).
            hard: ``True`` for 3DBallHard observations, ``False`` for 3DBall.
            seed: Seed used by the first :meth:`reset` called without one.
            reset_ball_spin: Also zero the ball's angular velocity when an area resets (Unity
                keeps it).
            friction: Sliding friction between ball and cube (0 lets the ball slide instead of
                roll). Physics variants for studying the stand-in; the defaults are the
                shipped launchers'.
            contact_time_constant: Time constant of MuJoCo's soft contact in seconds (larger:
                softer); at least twice MuJoCo's step (0.02 / physics_substeps), its smallest
                stable value.
            physics_substeps: MuJoCo steps per Unity physics step (0.02 s): more allow a
                stiffer contact, nearer PhysX's rigid one. The platform still turns once per
                Unity step, as a teleported collider does, and angular drag is applied per
                Unity step.

        Raises:
            ValueError: ``num_areas`` is not a positive integer, or a physics option is out
                of range.
        """
        if isinstance(num_areas, bool) or not isinstance(num_areas, int) or num_areas < 1:
            raise ValueError(f"num_areas: expected a positive int, got {num_areas!r}")
        _check_physics_option("friction", friction, minimum=0.0)
        if (
            isinstance(physics_substeps, bool)
            or not isinstance(physics_substeps, int)
            or not 1 <= physics_substeps <= 100
        ):
            raise ValueError(
                f"physics_substeps: expected an int from 1 to 100, got {physics_substeps!r}"
            )
        timestep = PHYSICS_TIMESTEP / physics_substeps
        _check_physics_option("contact_time_constant", contact_time_constant, minimum=2 * timestep)
        self.num_envs = num_areas
        self.hard = bool(hard)
        self.reset_ball_spin = bool(reset_ball_spin)
        self._initial_seed = seed

        self.single_action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        if self.hard:
            self.single_observation_space = spaces.Tuple(
                (
                    spaces.Box(-np.inf, np.inf, (3 * NUM_STACKED,), np.float32),
                    spaces.Box(-np.inf, np.inf, (2 * NUM_STACKED,), np.float32),
                )
            )
        else:
            self.single_observation_space = spaces.Box(-np.inf, np.inf, (8,), np.float32)
        self.action_space = batch_space(self.single_action_space, num_areas)
        self.observation_space = batch_space(self.single_observation_space, num_areas)

        self._model = mujoco.MjModel.from_xml_string(
            _model_xml(num_areas, float(friction), float(contact_time_constant), timestep)
        )
        self._data = mujoco.MjData(self._model)
        self._scratch = mujoco.MjData(self._model)
        model = self._model
        self._ball_body = np.array([model.body(f"ball{i}").id for i in range(num_areas)])
        self._ball_geom = np.array([model.geom(f"ball{i}").id for i in range(num_areas)])
        self._cube_pos = np.array([model.body(f"cube{i}").pos for i in range(num_areas)])
        self._spin_decay = 1.0 - ANGULAR_DRAG * PHYSICS_TIMESTEP
        self._substeps = physics_substeps

        self._parameters = dict(DEFAULT_PARAMETERS)
        self._area_mass = np.ones(num_areas)
        self._area_scale = np.ones(num_areas)
        self._rngs: list[np.random.Generator] = []
        self._quat = np.tile([0.0, 0.0, 0.0, 1.0], (num_areas, 1))
        self._decisions = np.zeros(num_areas, dtype=np.int64)
        self._pending_reset = np.zeros(num_areas, dtype=bool)
        self._pos_stack = np.zeros((num_areas, NUM_STACKED, 3))
        self._rot_stack = np.zeros((num_areas, NUM_STACKED, 2))
        self._needs_full_reset = True

    @property
    def behavior_name(self) -> str:
        """``"3DBallHard"`` or ``"3DBall"``."""
        return BEHAVIOR_NAMES[1] if self.hard else BEHAVIOR_NAMES[0]

    @property
    def observation_names(self) -> tuple[str, ...]:
        """Names Unity gives the observations' sensors, in observation order."""
        return _HARD_OBSERVATION_NAMES if self.hard else _EASY_OBSERVATION_NAMES

    @property
    def environment_parameters(self) -> dict[str, float]:
        """All environment parameters set so far (with defaults), unknown keys included."""
        return dict(self._parameters)

    @property
    def ball_mass(self) -> np.ndarray:
        """``(num_areas,)`` ball masses in the physics model."""
        return self._model.body_mass[self._ball_body].copy()

    @property
    def ball_radius(self) -> np.ndarray:
        """``(num_areas,)`` ball radii in the physics model."""
        return self._model.geom_size[self._ball_geom, 0].copy()

    @property
    def platform_rotation(self) -> np.ndarray:
        """``(num_areas, 4)`` cube orientations as Unity quaternions ``(x, y, z, w)``."""
        return self._quat.copy()

    @property
    def episode_decisions(self) -> np.ndarray:
        """``(num_areas,)`` decisions taken in each slot's current episode."""
        return self._decisions.copy()

    @property
    def mj_model(self) -> mujoco.MjModel:
        """The MuJoCo model holding all areas (read it, do not edit it)."""
        return self._model

    @property
    def mj_data(self) -> mujoco.MjData:
        """The MuJoCo state of all areas (read it, do not edit it)."""
        return self._data

    def set_environment_parameters(self, parameters: Mapping[str, float]) -> None:
        """Sets environment parameters, like Unity's ``EnvironmentParametersChannel``.

        ``mass`` and ``scale`` (default 1.0) take effect at each area's next reset. Other keys
        are stored (see :attr:`environment_parameters`) and otherwise ignored, as in Unity.

        Args:
            parameters: Parameter names to values; merged into the current parameters.

        Raises:
            TypeError: A name is not a string or a value is not a number.
            ValueError: ``mass`` or ``scale`` is not a finite number above 0.
        """
        self._parameters.update(_validated_parameters(parameters))

    def reset(
        self,
        *,
        seed: int | Sequence[int] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[Observation, dict[str, Any]]:
        """Resets every area.

        Args:
            seed: An int seeds one independent random stream per area; a sequence gives each
                area its own seed. ``None`` keeps the current streams (the constructor's seed,
                or fresh entropy, on the first reset).
            options: Unused.

        Returns:
            The observations and an empty info dict.

        Raises:
            ValueError: A seed sequence does not have one seed per area.
        """
        if seed is None and not self._rngs:
            seed = self._initial_seed
        if seed is not None or not self._rngs:
            self._rngs = self._make_rngs(seed)
        mujoco.mj_resetData(self._model, self._data)
        self._quat[:] = (0.0, 0.0, 0.0, 1.0)
        self._reset_areas(np.arange(self.num_envs))
        self._needs_full_reset = False
        return self._observe(self._current_frame()), {}

    def step(
        self, actions: np.ndarray
    ) -> tuple[Observation, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Advances every area by one decision (5 physics steps).

        Args:
            actions: ``(num_areas, 2)`` actions; values are clamped to [-1, 1].

        Returns:
            observations, rewards ``(num_areas,)`` float64, terminated and truncated
            ``(num_areas,)`` bool, and an empty info dict.

        Raises:
            RuntimeError: :meth:`reset` has not been called.
            ValueError: The actions have the wrong shape or are not finite.
        """
        if self._needs_full_reset:
            raise RuntimeError("call reset() before step()")
        n = self.num_envs
        act = np.asarray(actions, dtype=np.float64)
        if act.shape != (n, 2):
            raise ValueError(f"actions: expected shape ({n}, 2), got {act.shape}")
        if not np.isfinite(act).all():
            raise ValueError(f"actions: expected finite values, got {act.tolist()}")
        resetting = self._pending_reset.copy()
        active = ~resetting
        act = np.where(active[:, None], np.clip(act, -1.0, 1.0) * 2.0, 0.0)

        quats = _unity_rotation_sequence(self._quat, act[:, 0], act[:, 1])
        mj_quats = quats[:, :, (3, 0, 2, 1)] * (1.0, -1.0, -1.0, -1.0)
        model, data = self._model, self._data
        qpos = data.qpos.reshape(n, 7)
        qvel = data.qvel.reshape(n, 6)
        pos = np.empty((DECISION_PERIOD, n, 3))
        vel = np.empty((DECISION_PERIOD, n, 3))
        for k in range(DECISION_PERIOD):
            data.mocap_quat[:] = mj_quats[k]
            for _ in range(self._substeps):
                mujoco.mj_step(model, data)
            qvel[:, 3:] *= self._spin_decay
            pos[k] = qpos[:, :3]
            vel[k] = qvel[:, :3]

        delta = pos - self._cube_pos
        lost = (delta[:, :, 2] < -2.0) | (np.abs(delta[:, :, 0]) > 3.0)
        lost |= np.abs(delta[:, :, 1]) > 3.0
        lost &= active
        fell = lost.any(axis=0)
        last = np.where(fell, lost.argmax(axis=0), DECISION_PERIOD - 1)
        rows = np.arange(n)
        self._quat = quats[last, rows]
        self._decisions[active] += 1
        terminated = fell
        truncated = active & ~fell & (self._decisions >= MAX_DECISIONS)
        rewards = np.where(active, np.where(fell, REWARD_FALL, REWARD_ALIVE), 0.0)

        delta_u = _mj_to_unity(delta[last, rows])
        vel_u = _mj_to_unity(vel[last, rows])
        if resetting.any():
            areas = np.flatnonzero(resetting)
            self._reset_areas(areas)
            fresh_delta, fresh_vel, _ = self._current_frame()
            delta_u[areas] = fresh_delta[areas]
            vel_u[areas] = fresh_vel[areas]
        self._pending_reset = terminated | truncated
        return self._observe((delta_u, vel_u, self._quat)), rewards, terminated, truncated, {}

    def close(self, **kwargs: Any) -> None:
        """Releases nothing (MuJoCo frees its buffers with the objects); marks the env closed."""
        self.closed = True

    def _make_rngs(self, seed: int | Sequence[int] | None) -> list[np.random.Generator]:
        """One random stream per area, derived from ``seed``."""
        if seed is None or isinstance(seed, (int, np.integer)):
            children = np.random.SeedSequence(seed).spawn(self.num_envs)
            return [np.random.default_rng(child) for child in children]
        seeds = list(seed)
        if len(seeds) != self.num_envs:
            raise ValueError(f"seed: expected {self.num_envs} seeds, got {len(seeds)}")
        return [np.random.default_rng(s) for s in seeds]

    def _reset_areas(self, areas: np.ndarray) -> None:
        """Unity's ``OnEpisodeBegin`` for the given areas, then fresh stacks and counters."""
        model, data = self._model, self._data
        qpos = data.qpos.reshape(self.num_envs, 7)
        qvel = data.qvel.reshape(self.num_envs, 6)
        warm = data.qacc_warmstart.reshape(self.num_envs, 6)
        mass = self._parameters["mass"]
        scale = self._parameters["scale"]
        changed = False
        for i in areas:
            rng = self._rngs[i]
            tilt_x = rng.uniform(-10.0, 10.0)
            tilt_z = rng.uniform(-10.0, 10.0)
            ball_x = rng.uniform(-1.5, 1.5)
            ball_z = rng.uniform(-1.5, 1.5)
            self._quat[i] = _angle_axis_product(tilt_x, tilt_z)
            qpos[i, :3] = self._cube_pos[i] + (ball_x, ball_z, 4.0)
            qvel[i, :3] = 0.0
            if self.reset_ball_spin:
                qvel[i, 3:] = 0.0
            warm[i] = 0.0
            if mass != self._area_mass[i] or scale != self._area_scale[i]:
                self._set_ball(i, mass, scale)
                changed = True
        if changed:
            mujoco.mj_setConst(model, self._scratch)
        data.mocap_quat[areas] = _unity_to_mujoco_quat(self._quat[areas])
        self._decisions[areas] = 0
        self._pending_reset[areas] = False
        self._pos_stack[areas] = 0.0
        self._rot_stack[areas] = 0.0

    def _set_ball(self, area: int, mass: float, scale: float) -> None:
        """Gives one area's ball a new mass and radius (solid-sphere inertia)."""
        model = self._model
        body, geom = self._ball_body[area], self._ball_geom[area]
        radius = BALL_RADIUS * scale
        model.body_mass[body] = mass
        model.body_inertia[body] = 0.4 * mass * radius * radius
        model.geom_size[geom, 0] = radius
        model.geom_rbound[geom] = radius
        model.geom_aabb[geom] = (0.0, 0.0, 0.0, radius, radius, radius)
        self._area_mass[area] = mass
        self._area_scale[area] = scale

    def _current_frame(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Ball position relative to the cube and ball velocity (Unity frame), cube quaternion."""
        n = self.num_envs
        qpos = self._data.qpos.reshape(n, 7)
        qvel = self._data.qvel.reshape(n, 6)
        return _mj_to_unity(qpos[:, :3] - self._cube_pos), _mj_to_unity(qvel[:, :3]), self._quat

    def _observe(self, frame: tuple[np.ndarray, np.ndarray, np.ndarray]) -> Observation:
        """Builds the batch observation from one frame, pushing it onto the stacks if hard.

        Stacks of areas that have just been reset were zeroed by :meth:`_reset_areas`.
        """
        delta, vel, quat = frame
        rot = quat[:, (2, 0)]
        if not self.hard:
            return np.concatenate((rot, delta, vel), axis=1).astype(np.float32)
        self._pos_stack[:, :-1] = self._pos_stack[:, 1:]
        self._rot_stack[:, :-1] = self._rot_stack[:, 1:]
        self._pos_stack[:, -1] = delta
        self._rot_stack[:, -1] = rot
        n = self.num_envs
        return (
            self._pos_stack.reshape(n, -1).astype(np.float32),
            self._rot_stack.reshape(n, -1).astype(np.float32),
        )


def make_ball3d(
    name: str, *, num_areas: int = 12, seed: int | None = None, **kwargs: Any
) -> Ball3DVectorEnv:
    """Builds the stand-in for a Unity behavior by name.

    Args:
        name: ``"3DBall"`` or ``"3DBallHard"``.
        num_areas: Number of agent areas.
        seed: Seed used by the first reset.
        **kwargs: Further keyword options of :class:`Ball3DVectorEnv`.

    Returns:
        The vector environment.

    Raises:
        ValueError: ``name`` is not one of :data:`BEHAVIOR_NAMES`.
    """
    if name not in BEHAVIOR_NAMES:
        raise ValueError(f"unknown behavior {name!r}: expected one of {', '.join(BEHAVIOR_NAMES)}")
    return Ball3DVectorEnv(num_areas=num_areas, hard=name == BEHAVIOR_NAMES[1], seed=seed, **kwargs)


__all__ = [
    "BEHAVIOR_NAMES",
    "Ball3DVectorEnv",
    "make_ball3d",
]
