"""Probe of the stand-in's ball dynamics (read-only use of the package): rolling acceleration on a
fixed tilt, landing bounce, slip ratio. One area, zero actions (platform keeps its reset tilt)."""

import math

import numpy as np

from mlagents_modelreg.envs.ball3d import (
    Ball3DVectorEnv,
    _angle_axis_product,
    _unity_to_mujoco_quat,
)

env = Ball3DVectorEnv(num_areas=1, seed=0)
for tilt in (5.0, 10.0, 20.0):
    env.reset(seed=0)
    # fixed tilt about Unity z only, ball above centre
    env._quat[0] = _angle_axis_product(0.0, tilt)
    env._data.mocap_quat[0] = _unity_to_mujoco_quat(env._quat[[0]])[0]
    qpos = env._data.qpos.reshape(1, 7)
    qvel = env._data.qvel.reshape(1, 6)
    qpos[0, :3] = env._cube_pos[0] + (0.0, 0.0, 4.0)
    qvel[0] = 0
    import mujoco

    mujoco.mj_forward(env._model, env._data)
    t, vs, vz, ws = [], [], [], []
    for k in range(150):
        env._data.mocap_quat[0] = _unity_to_mujoco_quat(env._quat[[0]])[0]
        mujoco.mj_step(env._model, env._data)
        qvel[0, 3:] *= env._spin_decay
        t.append((k + 1) * 0.02)
        vs.append(qvel[0, :3].copy())
        ws.append(qvel[0, 3:].copy())
        if abs(qpos[0, 0] - env._cube_pos[0, 0]) > 3 or qpos[0, 2] < -2:
            break
    vs = np.array(vs)
    ws = np.array(ws)
    t = np.array(t)
    speed = np.linalg.norm(vs, axis=1)
    # landing: first step where vertical speed stops being free fall
    land = int(np.argmax(np.abs(vs[:, 2] + 9.81 * t) > 0.05))
    up_after = vs[land : land + 10, 2].max()
    # fit acceleration along the slope over 15 steps starting 5 steps after landing
    a0, a1 = land + 5, min(land + 20, len(t) - 1)
    acc = (speed[a1] - speed[a0]) / (t[a1] - t[a0])
    th = math.radians(tilt)
    slip = np.linalg.norm(ws[a1]) * 0.5 / max(speed[a1], 1e-9)
    print(
        f"tilt {tilt:4.1f} deg: landing at step {land}, "
        f"impact |vz| {abs(vs[land - 1, 2]):.2f} m/s, "
        f"max vz within 10 steps after {up_after:+.3f}; slope acc {acc:.3f} m/s^2 "
        f"(rolling 5/7 g sin {5 / 7 * 9.81 * math.sin(th):.3f}, "
        f"sliding g sin {9.81 * math.sin(th):.3f}); "
        f"omega*r/v {slip:.3f}; fell off after {len(t)} physics steps"
    )
